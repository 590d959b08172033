"""Shared fixtures: where the build is, and how to run the analysis.

ctest runs these with MOSAIC_BIN_DIR (build/bin) and MOSAIC_SOURCE_DIR set.
"""
import os
import sys
from pathlib import Path

SOURCE = Path(os.environ.get("MOSAIC_SOURCE_DIR", Path(__file__).resolve().parents[3]))
BIN = Path(os.environ.get("MOSAIC_BIN_DIR", SOURCE / "build" / "bin"))
PYTHONPATH = str(SOURCE / "components" / "analysis")


def python_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = PYTHONPATH + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def analysis(*args):
    """python3 -m mosaic_analysis ARGS (plot)."""
    return [sys.executable, "-m", "mosaic_analysis", *[str(a) for a in args]]
