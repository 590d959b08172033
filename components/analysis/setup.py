"""Builds mosaic_analysis with the repository files it reads, copied into the
package as mosaic_analysis/share/: launch_scripts/paper_numbers.yaml and its
reader bridge/codegen/mosaic_tables.py. An installed copy reads those; a
source checkout (PYTHONPATH, editable install) reads the repository's. The
metadata is in pyproject.toml."""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

REPO = Path(__file__).resolve().parents[2]
SHARED = {"paper_numbers.yaml": REPO / "launch_scripts" / "paper_numbers.yaml",
          "mosaic_tables.py": REPO / "bridge" / "codegen" / "mosaic_tables.py"}


class BuildPy(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads the repository's files in place
        dest = Path(self.build_lib) / "mosaic_analysis" / "share"
        dest.mkdir(parents=True, exist_ok=True)
        for name, src in SHARED.items():
            if not src.is_file():
                raise SystemExit(f"setup.py: {src} is missing: build mosaic_analysis from a mosaic-mr checkout "
                                 "(pip install ./components/analysis)")
            shutil.copyfile(src, dest / name)


setup(cmdclass={"build_py": BuildPy})
