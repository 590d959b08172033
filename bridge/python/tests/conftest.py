"""Shared fixtures: where the build is, and child processes that always end.

ctest runs these with MOSAIC_BIN_DIR (build/bin) and MOSAIC_SOURCE_DIR set;
every DDS run is on loopback (the launch files' loopback profile, the
monitor's default) and on a domain id of its own.
"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("MOSAIC_SOURCE_DIR", Path(__file__).resolve().parents[3]))
BIN = Path(os.environ.get("MOSAIC_BIN_DIR", SOURCE / "build" / "bin"))
PYTHONPATH = str(SOURCE / "bridge" / "python")


def python_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = PYTHONPATH + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.pop("CYCLONEDDS_URI", None)  # the loopback profile, as in every test
    env.pop("ROS_DOMAIN_ID", None)
    return env


class Children:
    """Starts processes in their own process groups; ends every one at teardown."""

    def __init__(self):
        self.procs = []

    def start(self, args, log: Path, env=None):
        f = open(log, "w")
        p = subprocess.Popen([str(a) for a in args], stdout=f, stderr=subprocess.STDOUT, env=env or python_env(),
                             start_new_session=True)
        p.log = log
        self.procs.append((p, f))
        return p

    def end_all(self):
        for p, f in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
            f.close()


@pytest.fixture
def children():
    c = Children()
    yield c
    c.end_all()


def dds(*args):
    """python3 -m mosaic_dds ARGS (monitor, record, topics)."""
    return [sys.executable, "-m", "mosaic_dds", *[str(a) for a in args]]

