"""The `cyclonedds` command-line tool (PyPI package cyclonedds) against a live run.

`cyclonedds ls` lists every topic of the run with its ROS-mangled name and
type name on both vendors; `cyclonedds typeof` prints the responsibility
topic's type on the Cyclone backend, learned from the XTypes type
information Cyclone announces. (Fast DDS 2.9: see the README, "Watching a
run": its type information is off by default because Cyclone rejects it.)
Against a run with DDS Security the tool, having no credentials, lists none
of the run's topics, on both vendors.
"""
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import BIN, SOURCE, python_env

TOOL = Path(sys.executable).parent / "cyclonedds"
TOPICS = {
    "state": "State", "action": "Action", "reward/estimate": "RewardEstimate",
    "reward/responsibility": "Responsibility", "forward/prediction": "ForwardPrediction",
    "forward/responsibility": "Responsibility", "rl/candidates": "RlCandidates",
    "rl/responsibility": "Responsibility", "trial_summary": "TrialSummary",
}


def tool(*args):
    env = python_env()
    env["COLUMNS"] = "200"  # rich draws its tables to the terminal width
    from mosaic_dds.live import loopback_config

    env["CYCLONEDDS_URI"] = loopback_config()
    return subprocess.run([str(TOOL), *[str(a) for a in args], "--suppress-progress-bar", "--color", "none"],
                          env=env, capture_output=True, text=True, timeout=60)


def start_run(children, tmp_path, vendor, domain):
    # A whole seed takes about 20 s: long enough to look at; ended at teardown.
    # The run is distributed so that every topic has a writer on the wire
    # (in one process, samples between components never reach DDS). --ns:
    # a launch's own namespace is unique by default; the test reads rt/pendulum/.
    run = children.start([BIN / "mosaic_launch", SOURCE / "launch_scripts" / "pendulum_distributed.yaml", "--dds", vendor,
                          "--domain", domain, "--ns", "pendulum", "--seeds", 1, "--out", tmp_path / "run"],
                         tmp_path / "run.log")
    end = time.monotonic() + 30
    while "ready on" not in (tmp_path / "run.log").read_text():
        assert run.poll() is None and time.monotonic() < end, (tmp_path / "run.log").read_text()
        time.sleep(0.1)
    return run


@pytest.mark.parametrize("vendor,domain", [("cyclonedds", 64), ("fastdds", 65)])
def test_ls_lists_the_ros_mangled_topics(children, tmp_path, vendor, domain):
    start_run(children, tmp_path, vendor, domain)
    r = tool("ls", "--id", domain, "-r", 3)
    assert r.returncode == 0, r.stdout + r.stderr
    for topic, type_name in TOPICS.items():
        assert "rt/pendulum/" + topic + " " in r.stdout, topic + "\n" + r.stdout
        assert "mosaic_msgs::msg::dds_::%s_" % type_name in r.stdout, type_name
    if vendor == "cyclonedds":
        assert "XTypes Type ID" in r.stdout and "COMPLETE" in r.stdout


def test_typeof_prints_the_responsibility_type_on_cyclone(children, tmp_path):
    start_run(children, tmp_path, "cyclonedds", 66)
    r = tool("typeof", "rt/pendulum/rl/responsibility", "--id", 66, "-r", 3)
    assert r.returncode == 0, r.stdout + r.stderr
    idl = " ".join(r.stdout.split())
    assert "module mosaic_msgs { module msg { module dds_ {" in idl, r.stdout
    assert "struct Responsibility_ {" in idl
    for field in ("string run_id;", "unsigned long long step;", "double sim_time;", "string layer;",
                  "sequence<string> module_ids;", "sequence<double> responsibility;", "sequence<double> next_prior;"):
        assert field in idl, field + "\n" + r.stdout


@pytest.mark.parametrize("vendor,domain", [("cyclonedds", 67), ("fastdds", 68)])
def test_ls_sees_no_topic_of_a_secure_run(children, tmp_path, vendor, domain):
    """A run with DDS Security (README "DDS Security"): the tool, a participant
    without credentials, lists none of its topics (the test above is the
    control: the same tool lists every topic of a plain run)."""
    import os

    ns = "pendulum_ls%d" % os.getpid()
    creds = tmp_path / "creds"
    made = subprocess.run(["/usr/bin/python3", str(SOURCE / "launch_scripts" / "make_security"), str(creds), "--ns", ns,
                           "--launch", str(SOURCE / "launch_scripts" / "pendulum_distributed.yaml")],
                          capture_output=True, text=True, timeout=60)
    assert made.returncode == 0, made.stdout + made.stderr
    run = children.start([BIN / "mosaic_launch", SOURCE / "launch_scripts" / "pendulum_distributed.yaml", "--dds", vendor,
                          "--domain", domain, "--ns", ns, "--seeds", 1, "--security", creds, "--out", tmp_path / "run"],
                         tmp_path / "run.log")
    end = time.monotonic() + 60
    while (tmp_path / "run.log").read_text().count("ready on") < 4:  # every process authenticated and started
        assert run.poll() is None and time.monotonic() < end, (tmp_path / "run.log").read_text()
        time.sleep(0.1)
    r = tool("ls", "--id", domain, "-r", 3)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "rt/" + ns not in r.stdout, r.stdout
    assert run.poll() is None, (tmp_path / "run.log").read_text()  # the run was there all along
