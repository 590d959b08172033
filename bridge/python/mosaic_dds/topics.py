"""Topic names of a run (components/framework/pendulum_run.hpp, topics::)."""

STATE = "state"
ACTION = "action"
REWARD_RESPONSIBILITY = "reward/responsibility"
FORWARD_RESPONSIBILITY = "forward/responsibility"
RL_RESPONSIBILITY = "rl/responsibility"
TRIAL_SUMMARY = "trial_summary"

# (topic, type) a monitor follows.
MONITORED = [
    (STATE, "State"),
    (REWARD_RESPONSIBILITY, "Responsibility"),
    (FORWARD_RESPONSIBILITY, "Responsibility"),
    (RL_RESPONSIBILITY, "Responsibility"),
    (TRIAL_SUMMARY, "TrialSummary"),
]


def ros_name(namespace: str, name: str) -> str:
    """The ROS 2 topic name (/ns/name); DDS carries it as rt/ns/name."""
    ns = namespace.strip("/")
    return f"/{ns}/{name}" if ns else f"/{name}"


def dds_name(namespace: str, name: str) -> str:
    return "rt" + ros_name(namespace, name)
