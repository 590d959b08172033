"""Where mosaic_dds finds the repository files it reads.

An installed copy carries them in mosaic_dds/share/ (setup.py copies them
there when the package is built); a source checkout (PYTHONPATH or an
editable install) reads them in place:
  msg/*.idl         idl/msg/*.idl, the message types
  topics.yaml       idl/topics.yaml, the topic table
  mosaic_idl.py     bridge/codegen/mosaic_idl.py, the IDL parser
  mosaic_tables.py  bridge/codegen/mosaic_tables.py, the table reader
"""
import importlib.util
from pathlib import Path

SHARE = Path(__file__).resolve().parent / "share"
REPO = Path(__file__).resolve().parents[3]
IN_REPO = {
    "msg": REPO / "idl" / "msg",
    "topics.yaml": REPO / "idl" / "topics.yaml",
    "mosaic_idl.py": REPO / "bridge" / "codegen" / "mosaic_idl.py",
    "mosaic_tables.py": REPO / "bridge" / "codegen" / "mosaic_tables.py",
}


def path(name: str) -> Path:
    """The shipped copy of `name` (a key of IN_REPO) when installed, else the repository's."""
    return SHARE / name if SHARE.is_dir() else IN_REPO[name]


def module(name: str):
    """One of the codegen scripts (mosaic_idl, mosaic_tables), imported from path()."""
    p = path(name + ".py")
    spec = importlib.util.spec_from_file_location(name, p)
    if spec is None or not p.exists():
        raise SystemExit(f"mosaic_dds: cannot find {p} (reinstall mosaic_dds from a mosaic-mr checkout)")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
