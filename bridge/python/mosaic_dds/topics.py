"""The topics of a run, from the one topic table (idl/topics.yaml).

The C++ build makes mosaic::topics::<id> (mosaic/topics.hpp) from the same
file with the same reader (bridge/codegen/mosaic_tables.py), and the README's
topic table is markdown() of it (tested).
"""
from . import share

_tables = share.module("mosaic_tables")
TABLE = _tables.load_topics(str(share.path("topics.yaml")))
NAME = {t["id"]: t["name"] for t in TABLE}  # id (the C++ name) -> name
TYPE = {t["name"]: t["type"] for t in TABLE}  # name -> message type

STATE = NAME["state"]
ACTION = NAME["action"]
REWARD_RESPONSIBILITY = NAME["reward_responsibility"]
FORWARD_RESPONSIBILITY = NAME["forward_responsibility"]
RL_RESPONSIBILITY = NAME["rl_responsibility"]
TRIAL_SUMMARY = NAME["trial_summary"]

# (topic, type) a monitor follows.
MONITORED = [(t, TYPE[t]) for t in (STATE, REWARD_RESPONSIBILITY, FORWARD_RESPONSIBILITY, RL_RESPONSIBILITY, TRIAL_SUMMARY)]


def markdown() -> str:
    """The README's topic table."""
    return _tables.markdown_topics(TABLE)


def ros_name(namespace: str, name: str) -> str:
    """The ROS 2 topic name (/ns/name); DDS carries it as rt/ns/name."""
    ns = namespace.strip("/")
    return f"/{ns}/{name}" if ns else f"/{name}"


def dds_name(namespace: str, name: str) -> str:
    return "rt" + ros_name(namespace, name)
