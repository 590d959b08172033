"""Reading results folders (the files mosaic_pendulum and the recorder write) and writing figures and reports."""
import csv
import json
import os
import tempfile
from pathlib import Path

SUB_ENVIRONMENTS = ["purple", "cyan", "blue", "green"]


def save_png(fig, path: Path):
    """A matplotlib figure as PNG, written beside the final name and renamed."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    path = Path(path)
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, path)


def write_atomic(path: Path, text: str):
    """Writes beside the final name, then renames: never a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def read_csv(path: Path) -> list:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class Run:
    """One results folder: trials.csv, blocks.csv, modules.json, summary.json."""

    def __init__(self, folder):
        self.folder = Path(folder)
        missing = [n for n in ("trials.csv", "blocks.csv", "summary.json") if not (self.folder / n).exists()]
        if missing:
            raise FileNotFoundError(f"{self.folder}: not a results folder (missing {', '.join(missing)})")
        self.summary = json.loads((self.folder / "summary.json").read_text())
        self.trials = read_csv(self.folder / "trials.csv")
        self.blocks = read_csv(self.folder / "blocks.csv")
        mpath = self.folder / "modules.json"
        self.modules = json.loads(mpath.read_text()) if mpath.exists() else None
        self.module_letters = [c[len("lambda_c_"):] for c in (self.blocks[0].keys() if self.blocks else []) if c.startswith("lambda_c_")]

    @property
    def label(self) -> str:
        return f"{self.summary.get('algorithm', '?')} tau={self.summary.get('tau', '?')}"


def find_runs(folder) -> list:
    """The run in `folder`, or the runs in its sub-folders (a --study output)."""
    folder = Path(folder)
    if (folder / "summary.json").exists():
        return [Run(folder)]
    runs = [Run(p) for p in sorted(folder.iterdir()) if (p / "summary.json").exists()]
    if not runs:
        raise FileNotFoundError(f"{folder}: no results folder here (no summary.json in it or its sub-folders)")
    return runs
