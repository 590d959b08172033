"""Builds mosaic_dds with the repository files it reads, copied into the
package as mosaic_dds/share/ (see mosaic_dds/share.py): the message types
idl/msg/*.idl, the topic table idl/topics.yaml and their readers in
bridge/codegen. An installed copy reads those; a source checkout (PYTHONPATH,
editable install) reads the repository's. The metadata is in pyproject.toml."""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

REPO = Path(__file__).resolve().parents[2]
SHARED = {"topics.yaml": REPO / "idl" / "topics.yaml",
          "mosaic_idl.py": REPO / "bridge" / "codegen" / "mosaic_idl.py",
          "mosaic_tables.py": REPO / "bridge" / "codegen" / "mosaic_tables.py"}
MESSAGES = REPO / "idl" / "msg"


class BuildPy(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads the repository's files in place
        dest = Path(self.build_lib) / "mosaic_dds" / "share"
        (dest / "msg").mkdir(parents=True, exist_ok=True)
        idl = sorted(MESSAGES.glob("*.idl"))
        missing = [str(src) for src in SHARED.values() if not src.is_file()] + ([] if idl else [str(MESSAGES / "*.idl")])
        if missing:
            raise SystemExit(f"setup.py: {', '.join(missing)} missing: build mosaic_dds from a mosaic-mr checkout "
                             "(pip install ./bridge/python)")
        for name, src in SHARED.items():
            shutil.copyfile(src, dest / name)
        for src in idl:
            shutil.copyfile(src, dest / "msg" / src.name)


setup(cmdclass={"build_py": BuildPy})
