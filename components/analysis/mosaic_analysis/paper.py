"""The paper's reference numbers, from launch_scripts/paper_numbers.yaml.

The one copy: mosaic_pendulum's comparison tables get them from the same file
(mosaic/paper_numbers.hpp, generated at build time) with the same reader,
bridge/codegen/mosaic_tables.py. An installed package carries both in
mosaic_analysis/share/ (setup.py copies them there); a source checkout reads
them in place.
"""
import importlib.util
from pathlib import Path

_SHARE = Path(__file__).resolve().parent / "share"
_REPO = Path(__file__).resolve().parents[3]


def _path(name: str, in_repo: Path) -> Path:
    return _SHARE / name if _SHARE.is_dir() else in_repo


NUMBERS_FILE = _path("paper_numbers.yaml", _REPO / "launch_scripts" / "paper_numbers.yaml")
_READER = _path("mosaic_tables.py", _REPO / "bridge" / "codegen" / "mosaic_tables.py")


def _load():
    spec = importlib.util.spec_from_file_location("mosaic_tables", _READER)
    if spec is None or not _READER.exists():
        raise SystemExit(f"mosaic_analysis: cannot find {_READER} (reinstall mosaic_analysis from a mosaic-mr checkout)")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.load_paper(str(NUMBERS_FILE))


_NUMBERS = _load()
# Section 3.3 and Figures 4b / 6: {algorithm: {sub-environment: (mean, std)}}
# over COMPARISON_RUNS runs at tau = COMPARISON_TAU [s].
COMPARISON = _NUMBERS["comparison"]["algorithms"]
COMPARISON_TAU = _NUMBERS["comparison"]["tau"]
COMPARISON_RUNS = _NUMBERS["comparison"]["runs"]
# Section 3.4: [{"tau": tau [s], "e2": {sub-environment: e2}}]
LEARNING_SPEED = _NUMBERS["learning_speed"]
