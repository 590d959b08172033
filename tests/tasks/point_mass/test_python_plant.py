"""The Python plant (python_plant.py, the cyclonedds package) controlled by the C++ learners.

The learners run as the generic reward, forward, rl and arbiter components in
one mosaic_container (point_mass_learners.yaml) on Cyclone DDS; the plant is
a Python process on the same domain, over loopback only. Its trials.csv
equals the library runner's (mosaic_point_mass) byte for byte: the plant's
arithmetic is the C++ plant's, the learners' numbers travel as doubles, and
both sides print doubles as %.17g. Every process started here is ended.
"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SOURCE = Path(os.environ.get("MOSAIC_SOURCE_DIR", HERE.parents[2]))
BIN = Path(os.environ.get("MOSAIC_BIN_DIR", SOURCE / "build" / "bin"))
DOMAIN = 89  # no other test uses it (tests/tasks/point_mass/point_mass_test.cpp: 86-88)


def env():
    e = dict(os.environ)
    e["PYTHONPATH"] = str(SOURCE / "bridge" / "python") + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.pop("CYCLONEDDS_URI", None)  # the loopback profile, as in every test
    e.pop("ROS_DOMAIN_ID", None)
    return e


@pytest.fixture
def children():
    procs = []

    def start(args, log):
        f = open(log, "w")
        p = subprocess.Popen([str(a) for a in args], stdout=f, stderr=subprocess.STDOUT, env=env(), start_new_session=True)
        procs.append((p, f))
        return p

    yield start
    for p, f in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        f.close()


def test_python_plant_equals_the_cpp_plant_byte_for_byte(children, tmp_path):
    config = HERE / "point_mass.yaml"
    ref = tmp_path / "reference"
    subprocess.run([os.environ.get("POINT_MASS_BIN", BIN / "mosaic_point_mass"), "--config", config, "--out", ref],
                   check=True, capture_output=True, timeout=120)
    # A namespace of this process's own (another checkout's test may run on the same domain);
    # the run id stays the launch file's, "point_mass", as for any container started by hand.
    ns = f"point_mass_t{os.getpid()}"
    learners = children([BIN / "mosaic_container", "--launch", HERE / "point_mass_learners.yaml", "--process", "learners",
                         "--domain", DOMAIN, "--ns", ns], tmp_path / "learners.log")
    plant = children([sys.executable, HERE / "python_plant.py", "--config", config, "--domain", DOMAIN, "--namespace", ns,
                      "--out", tmp_path / "python"], tmp_path / "plant.log")
    try:
        rc = plant.wait(240)
    except subprocess.TimeoutExpired:
        rc = None
    log = (tmp_path / "plant.log").read_text()
    assert rc == 0, log + "\n--- learners:\n" + (tmp_path / "learners.log").read_text()
    assert learners.wait(30) == 0, (tmp_path / "learners.log").read_text()
    expected = (ref / "trials.csv").read_bytes()
    assert expected.count(b"\n") == 1 + 2 * 16 * 10  # header, 2 seeds x 16 blocks x 10 trials
    assert (tmp_path / "python" / "trials.csv").read_bytes() == expected
    assert '"deadline_misses": 0' in (tmp_path / "python" / "summary.json").read_text(), log


def test_bad_experiment_file_is_one_line_naming_it(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("task: point_mass\nplant:\n  frictions: [0.5]\n")
    r = subprocess.run([sys.executable, HERE / "python_plant.py", "--config", bad, "--out", tmp_path / "out"],
                       env=env(), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "plant.frictions" in r.stderr and (str(bad) + ":3") in r.stderr, r.stderr
    assert not (tmp_path / "out" / "trials.csv").exists()
