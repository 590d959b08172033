"""trials.csv rows from TrialSummary messages, formatted as the C++ recorder
formats them (components/recorder), so `record` writes the recorder's file
byte for byte. Reading results folders is mosaic_analysis's business."""
import os
import tempfile
from pathlib import Path

MODULE_LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def fmt(v) -> str:
    """A number as the C++ writers print it (std::ostream, precision 17)."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    return "%.17g" % v


def trials_header(modules: int) -> list:
    return (["seed", "block", "trial", "sub_environment", "cumulative_reward", "over_rotated", "steps"]
            + [f"lambda_c_{MODULE_LETTERS[k]}" for k in range(modules)]
            + [f"td2_{MODULE_LETTERS[k]}" for k in range(modules)])


def trial_row(m) -> list:
    """A TrialSummary message as a trials.csv row."""
    return ([fmt(int(m.seed)), fmt(int(m.block)), fmt(int(m.trial)), m.sub_environment, fmt(float(m.cumulative_reward)),
             fmt(bool(m.over_rotated)), fmt(int(m.steps))]
            + [fmt(float(v)) for v in m.mean_lambda_c] + [fmt(float(v)) for v in m.mean_td2])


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
