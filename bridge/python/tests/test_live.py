"""The live paths against live runs on loopback.

The no-ROS monitor and record (cyclonedds package) follow a component run on
either vendor; record's trials.csv equals the recorder's byte for byte, and
every trial line the monitor prints matches the recorder's row. Without rclpy,
--via rclpy says how to get it and exits non-zero, and auto picks cyclonedds.
"""
import csv
import re
import subprocess
import time

import pytest

from conftest import BIN, SOURCE, dds, python_env

TRIAL = re.compile(r"^trial seed=(\d+) block=(\d+) trial=(\d+) env=(\w+) cumulative_reward=(\S+) over_rotated=(\d) steps=(\d+)")


def wait_for_line(path, text, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and text in path.read_text():
            return True
        time.sleep(0.05)
    return False


def longer_quick_run(tmp_path):
    """The shipped single-process launch file over a --quick schedule of 60
    trials per block (480 trials a seed, under a second with two seeds)."""
    params = (SOURCE / "launch_scripts" / "pendulum.yaml").read_text()
    head, tail = params.split("quick_schedule:", 1)
    tail = tail.replace("trials_per_block: 10", "trials_per_block: 60", 1)
    (tmp_path / "params.yaml").write_text(head + "quick_schedule:" + tail)
    launch_file = (SOURCE / "launch_scripts" / "pendulum_single_process.yaml").read_text()
    launch_file = launch_file.replace("parameters: pendulum.yaml", "parameters: %s" % (tmp_path / "params.yaml"))
    launch_file = launch_file.replace("qos: qos.yaml", "qos: %s" % (SOURCE / "launch_scripts" / "qos.yaml"))
    assert str(tmp_path / "params.yaml") in launch_file
    (tmp_path / "launch.yaml").write_text(launch_file)
    return tmp_path / "launch.yaml"


@pytest.mark.parametrize("vendor,domain", [("cyclonedds", 61), ("fastdds", 62)])
def test_monitor_and_record_follow_a_run(children, tmp_path, vendor, domain):
    common = ["--via", "cyclonedds", "--domain", domain, "--wait", 60]
    mon = children.start(dds("monitor", *common, "--interval", 0.2), tmp_path / "monitor.log")
    rec = children.start(dds("record", *common, "--out", tmp_path / "recorded"), tmp_path / "record.log")
    assert wait_for_line(tmp_path / "monitor.log", "monitor: cyclonedds"), (tmp_path / "monitor.log").read_text()
    assert wait_for_line(tmp_path / "record.log", "record: cyclonedds"), (tmp_path / "record.log").read_text()
    # --ns: the monitor's default namespace (a launch's own is unique by default).
    # --observers 2: step 0 waits until the monitor and the recorder have
    # matched the trial summaries. The run is over sooner than a Python
    # participant's discovery on a loaded host: without it, under two busy
    # loops, 2 of 10 Fast DDS runs ended before the monitor had seen the
    # plant's writer, and the monitor and the recorder got no trial at all.
    run = children.start([BIN / "mosaic_launch", longer_quick_run(tmp_path), "--dds", vendor, "--domain", domain, "--quick",
                          "--ns", "pendulum", "--seeds", 2, "--observers", 2, "--out", tmp_path / "run"], tmp_path / "run.log")
    assert run.wait(120) == 0, (tmp_path / "run.log").read_text()
    assert rec.wait(30) == 0, (tmp_path / "record.log").read_text()
    assert mon.wait(30) == 0, (tmp_path / "monitor.log").read_text()

    recorder = (tmp_path / "run" / "trials.csv").read_text()
    assert (tmp_path / "recorded" / "trials.csv").read_text() == recorder

    rows = {(r["seed"], r["block"], r["trial"]): r for r in csv.DictReader(recorder.splitlines())}
    log = (tmp_path / "monitor.log").read_text()
    seen = 0
    for line in log.splitlines():
        m = TRIAL.match(line)
        if not m:
            continue
        row = rows[m.group(1, 2, 3)]
        assert m.group(4) == row["sub_environment"]
        assert float(m.group(5)) == float(row["cumulative_reward"])
        assert m.group(6) == row["over_rotated"] and m.group(7) == row["steps"]
        seen += 1
    assert seen == len(rows), log  # trial_summary is reliable and transient-local: every trial
    assert "the run's writers are gone" in log


def rclpy_missing():
    try:
        import rclpy  # noqa: F401
        return False
    except ImportError:
        return True


@pytest.mark.skipif(not rclpy_missing(), reason="rclpy is installed here")
def test_rclpy_path_without_rclpy_says_how_to_get_it():
    r = subprocess.run(dds("monitor", "--via", "rclpy", "--wait", 1), env=python_env(), capture_output=True, text=True)
    assert r.returncode == 2
    assert "rclpy is not importable" in r.stderr and "colcon build" in r.stderr and "--via cyclonedds" in r.stderr


@pytest.mark.skipif(not rclpy_missing(), reason="rclpy is installed here")
def test_auto_picks_cyclonedds_without_rclpy():
    r = subprocess.run(dds("monitor", "--domain", 63, "--wait", 1), env=python_env(), capture_output=True, text=True)
    assert r.stdout.startswith("monitor: cyclonedds"), r.stdout + r.stderr
    assert r.returncode == 1 and "no run found" in r.stdout
