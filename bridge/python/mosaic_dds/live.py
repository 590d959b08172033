"""Live subscriptions to a running experiment, over rclpy or the cyclonedds package.

Both paths give the same thing: callbacks with message objects whose
attributes are the IDL fields, and a count of matched writers per topic (a
run has ended when the writers it had are gone). The cyclonedds path builds
its types from idl/msg/*.idl at start-up (mosaic_dds.idl) and, unless
CYCLONEDDS_URI is set, uses the loopback discovery profile every mosaic-mr
test and example uses (unicast on 127.0.0.1, no multicast), the same settings
as the C++ Cyclone backend (bridge/cyclonedds/cyclone_backend.cpp).
"""
import os
import sys
import time
import types as _types
from dataclasses import dataclass

from . import idl
from .topics import dds_name, ros_name

RCLPY_HELP = (
    "rclpy is not importable. Source a ROS 2 install (e.g. `source /opt/ros/humble/setup.bash`),\n"
    "build the interface package from idl/ in a workspace (`colcon build --base-paths <mosaic-mr>/idl`,\n"
    "then `source install/setup.bash`), or use the no-ROS path: --via cyclonedds\n"
    "(pip install cyclonedds; `launch_scripts/mosaic analysis` sets up a virtualenv with it)."
)
CYCLONEDDS_HELP = "the cyclonedds Python package is not importable: pip install cyclonedds (or run through `launch_scripts/mosaic analysis`)"


class LiveError(Exception):
    """A live path cannot be used; the message says how to get it."""


def loopback_config(peers=("127.0.0.1",), interfaces=("127.0.0.1",)) -> str:
    nics = "".join(f'<NetworkInterface address="{i}"/>' for i in interfaces)
    peer = "".join(f'<Peer address="{p}"/>' for p in peers)
    return (
        '<CycloneDDS><Domain id="any"><General><Interfaces>' + nics + "</Interfaces>"
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
        "<SPDPInterval>1s</SPDPInterval><Peers>" + peer + "</Peers></Discovery></Domain></CycloneDDS>"
    )


@dataclass
class Subscription:
    topic: str
    type_name: str
    reliable: bool
    callback: object
    handle: object = None


class CycloneSource:
    """The no-ROS path: the cyclonedds package from PyPI."""

    name = "cyclonedds"

    def __init__(self, namespace: str, domain: int, transport: str = "loopback"):
        try:
            from cyclonedds.domain import DomainParticipant  # noqa: F401
        except ImportError as e:
            raise LiveError(CYCLONEDDS_HELP) from e
        if transport == "loopback" and "CYCLONEDDS_URI" not in os.environ:
            os.environ["CYCLONEDDS_URI"] = loopback_config()
        from cyclonedds.domain import DomainParticipant

        self.namespace = namespace
        self.participant = DomainParticipant(domain)
        self.types = _cyclone_types()
        self.subs = []
        self._topics = {}

    def subscribe(self, topic: str, type_name: str, reliable: bool, callback):
        from cyclonedds.core import Policy, Qos
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        name = dds_name(self.namespace, topic)
        if name not in self._topics:
            self._topics[name] = Topic(self.participant, name, self.types[type_name])
        if reliable:  # trial summaries: every one, in order, including those before we joined
            qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepAll,
                      Policy.Durability.TransientLocal)
        else:  # per-step topics: never hold the run back
            qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1000))
        s = Subscription(topic, type_name, reliable, callback, DataReader(self.participant, self._topics[name], qos=qos))
        self.subs.append(s)
        return s

    def spin_once(self, timeout: float):
        import time

        got = 0
        for s in self.subs:
            for sample in s.handle.take(N=1000):
                if getattr(sample, "sample_info", None) is not None and not sample.sample_info.valid_data:
                    continue
                s.callback(sample)
                got += 1
        if not got:
            time.sleep(timeout)
        return got

    def matched_writers(self, s: Subscription) -> int:
        return s.handle.get_subscription_matched_status().current_count

    def close(self):
        self.subs.clear()


class RclpySource:
    """The ROS 2 path: rclpy with mosaic_msgs built from idl/."""

    name = "rclpy"

    def __init__(self, namespace: str, domain: int, transport: str = "loopback"):
        try:
            import rclpy
            import mosaic_msgs.msg  # noqa: F401
        except ImportError as e:
            raise LiveError(RCLPY_HELP) from e
        from rclpy.context import Context

        self.namespace = namespace
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("mosaic_dds", context=self.context)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.subs = []

    def subscribe(self, topic: str, type_name: str, reliable: bool, callback):
        import mosaic_msgs.msg
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        if reliable:
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        else:
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
        cls = getattr(mosaic_msgs.msg, type_name)
        handle = self.node.create_subscription(cls, ros_name(self.namespace, topic), callback, qos)
        s = Subscription(topic, type_name, reliable, callback, handle)
        self.subs.append(s)
        return s

    def spin_once(self, timeout: float):
        self.executor.spin_once(timeout_sec=timeout)
        return 1

    def matched_writers(self, s: Subscription) -> int:
        return self.node.count_publishers(ros_name(self.namespace, s.topic))

    def close(self):
        self.node.destroy_node()
        self.context.try_shutdown()


def open_source(via: str, namespace: str, domain: int, transport: str = "loopback"):
    """via: auto (rclpy when importable with mosaic_msgs, else cyclonedds), rclpy or cyclonedds."""
    if via == "rclpy":
        return RclpySource(namespace, domain, transport)
    if via == "cyclonedds":
        return CycloneSource(namespace, domain, transport)
    if via != "auto":
        raise LiveError(f"unknown live path '{via}' (expected auto, rclpy or cyclonedds)")
    try:
        return RclpySource(namespace, domain, transport)
    except LiveError:
        pass
    try:
        return CycloneSource(namespace, domain, transport)
    except LiveError as e:
        raise LiveError("neither rclpy nor cyclonedds is importable.\n" + RCLPY_HELP) from e


_CYCLONE_TYPES = None


def _cyclone_types() -> dict:
    """cyclonedds IdlStruct classes named as ROS 2 puts them on the wire."""
    global _CYCLONE_TYPES
    if _CYCLONE_TYPES is not None:
        return _CYCLONE_TYPES
    from dataclasses import dataclass as _dataclass

    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import float64, int32, sequence, uint32, uint64

    kinds = {
        "boolean": bool, "uint32": uint32, "uint64": uint64, "int32": int32, "double": float64,
        "float64": float64, "string": str, "seq_double": sequence[float64], "seq_string": sequence[str],
    }
    out = {}
    for name, fields in idl.messages().items():
        annotations = {member: kinds[kind] for kind, member in fields}

        def body(ns, annotations=annotations):
            ns["__annotations__"].update(annotations)

        cls = _types.new_class(f"{name}_", (IdlStruct,), {"typename": idl.wire_type_name(name)}, body)
        out[name] = _dataclass(cls)
    _CYCLONE_TYPES = out
    return out


class RunWatch:
    """When a followed run is over, for monitor and record alike.

    update(writers) returns None while it goes on, "gone" when the run's
    writers were seen and are gone, "idle" when nothing arrived (heard()) for
    `idle` seconds since they were seen (a writer's goodbye can be lost, and
    then its lease has to expire), "absent" when no run appeared in `wait`
    seconds. 0 turns idle or wait off.
    """

    def __init__(self, idle: float, wait: float):
        self.idle, self.wait = idle, wait
        self.start = self.last = time.monotonic()
        self.seen = False

    def heard(self):
        self.last = time.monotonic()

    def update(self, writers: int):
        now = time.monotonic()
        if writers > 0 and not self.seen:
            self.seen, self.last = True, now
        if self.seen and writers == 0:
            return "gone"
        if self.seen and self.idle and now - self.last > self.idle:
            return "idle"
        if not self.seen and self.wait and now - self.start > self.wait:
            return "absent"
        return None


def fail(e: Exception) -> int:
    print(f"mosaic_dds: {e}", file=sys.stderr)
    return 2
