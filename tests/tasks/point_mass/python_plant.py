#!/usr/bin/env python3
"""The point mass as a plant outside the C++ code, controlled by the C++ learners over DDS.

The plant side of the lock-step protocol (README "Adding your own plant"), in
Python with the `cyclonedds` package from PyPI (or rclpy with mosaic_msgs
where a ROS 2 install has them): it publishes State on rt/<ns>/state and
reads Action on rt/<ns>/action and the arbiter's Responsibility on
rt/<ns>/rl/responsibility, all reliable, volatile, keep-all (the `lockstep`
QoS profile). Its numbers are the C++ plant's (point_mass.hpp): Euler steps
with + - * / in the same order, the same splitmix64 initial states, so its
trials.csv equals the library runner's byte for byte.

  build/bin/mosaic_container --launch tests/tasks/point_mass/point_mass_learners.yaml --process learners --domain 7 &
  PYTHONPATH=bridge/python build/venv/bin/python tests/tasks/point_mass/python_plant.py \
      --config tests/tasks/point_mass/point_mass.yaml --domain 7 --out /tmp/pm-py

Exit status: 0 done, 1 the learners did not appear or the run failed, 2 bad input.
"""
import argparse
import math
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


class InputError(Exception):
    """Bad input; the message names it (file:line for the experiment file)."""


# --- the experiment file ------------------------------------------------------

def _scalar(text, where):
    if text.startswith("[") and text.endswith("]"):
        return [_scalar(t.strip(), where) for t in text[1:-1].split(",") if t.strip()]
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text in ("true", "false"):
        return text == "true"
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1]
    if any(c in text for c in "{}&*!|>"):
        raise InputError(f"{where}: this reader takes numbers, words and [lists] only, got '{text}'")
    return text


def load_experiment(path):
    """The experiment YAML as nested dicts, and {"block.key": line}. A subset of
    YAML: `key: value`, `key:` opening an indented block, values that are
    numbers, words, true/false or [flow, lists]; `#` comments. Numbers go
    through Python's float(), which rounds as yaml-cpp's reading does
    (correctly), so both sides hold the same doubles."""
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    root, where_of = {}, {}
    stack = [(-1, root, "")]
    for i, raw in enumerate(lines, 1):
        where = f"{path}:{i}"
        line = "" if raw.lstrip().startswith("#") else raw.split(" #", 1)[0].rstrip()
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip(" "))
        key, sep, value = line.strip().partition(":")
        if not sep or not key:
            raise InputError(f"{where}: expected 'key: value'")
        while indent <= stack[-1][0]:
            stack.pop()
        _, parent, prefix = stack[-1]
        name = prefix + key
        if key in parent:
            raise InputError(f"{where}: {name}: given twice")
        where_of[name] = i
        value = value.strip()
        if value:
            parent[key] = _scalar(value, where)
        else:
            parent[key] = {}
            stack.append((indent, parent[key], name + "."))
    return root, where_of


class Config:
    """The plant's part of the experiment file (defaults: point_mass.hpp's)."""

    def __init__(self, path):
        top, line = load_experiment(path)
        self.source = str(path)
        at = lambda name: f"{path}:{line.get(name, 1)}"  # noqa: E731
        task = top.get("task", "point_mass")
        if task != "point_mass":
            raise InputError(f"{at('task')}: task: this file is for the '{task}' task, expected 'point_mass'")

        def get(block, key, default, kind=float, check=None):
            v = top.get(block, {}).get(key, default) if block else top.get(key, default)
            name = f"{block}.{key}" if block else key
            if kind is list:
                if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)):
                    raise InputError(f"{at(name)}: {name}: expected a list of two numbers")
                return [float(x) for x in v]
            if not isinstance(v, (int, float)) or isinstance(v, bool) or (kind is int and not isinstance(v, int)):
                raise InputError(f"{at(name)}: {name}: expected {'an integer' if kind is int else 'a number'}, got {v!r}")
            v = kind(v)
            if check and not check(v):
                raise InputError(f"{at(name)}: {name}: out of range ({v})")
            return v

        pos = lambda v: v > 0  # noqa: E731
        self.seeds = get(None, "seeds", 2, int, pos)
        self.first_seed = get(None, "first_seed", 0, int, lambda v: v >= 0)
        self.mass = get("plant", "mass", 1.0, check=pos)
        self.frictions = get("plant", "frictions", [2.0, 6.0], list)
        self.force_limit = get("plant", "force_limit", 4.0, check=pos)
        self.dt = get("plant", "dt", 0.05, check=pos)
        self.targets = get("task_params", "targets", [-0.5, 0.5], list)
        self.action_cost = get("task_params", "action_cost", 0.1, check=pos)
        self.trial_seconds = get("task_params", "trial_seconds", 4.0, check=pos)
        self.position_range = get("task_params", "initial_position_range", 1.5, check=lambda v: v >= 0)
        self.velocity_range = get("task_params", "initial_velocity_range", 0.5, check=lambda v: v >= 0)
        self.blocks = get("schedule", "blocks", 16, int, lambda v: v >= 4 and v % 4 == 0)
        self.trials_per_block = get("schedule", "trials_per_block", 10, int, pos)
        self.rl_modules = get("rl_modules", "count", 4, int, pos)
        # std::lround(trial_seconds / dt), at least 1; round() would round halves to even
        q = self.trial_seconds / self.dt
        self.steps_per_trial = max(1, int(q + 0.5))


# --- the plant (point_mass.hpp, the same arithmetic) ----------------------------

MASK = (1 << 64) - 1


def splitmix64(z):
    z = (z + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def initial_state(c, seed, n):
    base = (seed << 32) + 2 * n
    w0 = (splitmix64(base) >> 11) * 2.0 ** -53
    w1 = (splitmix64(base + 1) >> 11) * 2.0 ** -53
    return c.position_range * (2.0 * w0 - 1.0), c.velocity_range * (2.0 * w1 - 1.0)


def sub_environment_of_block(block):
    return (block - 1) % 4


def sub_environment_name(env):
    return f"target{env // 2 + 1}-friction{env % 2 + 1}"


def clip_force(c, u):
    return min(max(u, -c.force_limit), c.force_limit)


def step(c, p, v, u, mu):
    a = (u - mu * v) / c.mass
    return p + c.dt * v, v + c.dt * a


def reward(c, env, p, u):
    d = p - c.targets[env // 2]
    return -(d * d) - 0.5 * c.action_cost * u * u


def fmt(x):
    """A double as C++'s ostream with precision 17 writes it (printf %.17g)."""
    return "%.17g" % x


def write_atomically(path, text):
    tmp = path.parent / f".{path.name}.tmp.{os.getpid()}"
    tmp.write_text(text)
    os.replace(tmp, path)


def write_trials(out, c, trials):
    ids = [chr(ord("A") + k) for k in range(c.rl_modules)]
    rows = ["seed,block,trial,sub_environment,cumulative_reward,steps" + "".join(",lambda_c_" + i for i in ids)]
    for t in trials:
        rows.append(",".join([str(t["seed"]), str(t["block"]), str(t["trial"]), sub_environment_name(t["env"]),
                              fmt(t["cumulative_reward"]), str(t["steps"])] + [fmt(x) for x in t["mean_lambda_c"]]))
    write_atomically(out / "trials.csv", "\n".join(rows) + "\n")


# --- DDS ------------------------------------------------------------------------

def _live():
    """The message types and the loopback profile: mosaic_dds (the bridge's
    Python package) where it exists, else mosaic_analysis (its older name)."""
    try:
        from mosaic_dds import live
    except ImportError:
        from mosaic_analysis import live
    return live


class CycloneLink:
    """State out, Action and rl/responsibility in, with the lock-step QoS."""

    def __init__(self, namespace, domain):
        live = _live()
        if "CYCLONEDDS_URI" not in os.environ:
            # Loopback only (NetworkInterface 127.0.0.1, no multicast, peer
            # 127.0.0.1), with the C++ backend's heartbeat cap of 50 ms
            # (bridge/cyclonedds/cyclone_backend.cpp): a lost State is repaired
            # in milliseconds, not after a backed-off heartbeat of seconds.
            os.environ["CYCLONEDDS_URI"] = live.loopback_config().replace(
                "</Discovery>", '</Discovery><Internal><HeartbeatInterval min="5ms" minsched="20ms" max="50ms">20ms'
                "</HeartbeatInterval></Internal>")
        from cyclonedds.core import Policy, Qos, ReadCondition, SampleState, ViewState, InstanceState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        self._duration = duration
        types = live._cyclone_types()
        self.State = types["State"]
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile, Policy.History.KeepAll)
        self.dp = DomainParticipant(domain)

        def topic(name, t):
            return Topic(self.dp, f"rt/{namespace.strip('/')}/{name}", types[t])

        self.state = DataWriter(self.dp, topic("state", "State"), qos=qos)
        self.action = DataReader(self.dp, topic("action", "Action"), qos=qos)
        self.resp = DataReader(self.dp, topic("rl/responsibility", "Responsibility"), qos=qos)
        self.ws = WaitSet(self.dp)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        for r in (self.action, self.resp):
            self.ws.attach(ReadCondition(r, mask))

    def ready(self, state_readers):
        """Every learner matched: no sample of the run is lost to discovery."""
        return (self.state.get_publication_matched_status().current_count >= state_readers
                and self.action.get_subscription_matched_status().current_count >= 1
                and self.resp.get_subscription_matched_status().current_count >= 1)

    def publish(self, **fields):
        self.state.write(self.State(**fields))

    def poll(self, timeout):
        """Waits up to `timeout` seconds for samples; returns (actions, responsibilities)."""
        self.ws.wait(self._duration(microseconds=max(1, int(timeout * 1e6))))
        take = lambda r: [s for s in r.take(N=256) if getattr(s, "sample_info", None) is None or s.sample_info.valid_data]  # noqa: E731
        return take(self.action), take(self.resp)

    def close(self):
        # Let the reliable last samples reach the learners before leaving.
        self.state.wait_for_acks(self._duration(seconds=5))


# --- the lock-step loop ----------------------------------------------------------

WINDOW = 64  # steps after the one waited for that a message may be for (lockstep.hpp kLockstepWindow)


class Failed(Exception):
    """deadline_misses_to_fail misses in a row: the run has failed."""


class Plant:
    def __init__(self, c, link, run_id, deadline, misses_to_fail):
        self.c, self.link, self.run_id, self.deadline, self.misses_to_fail = c, link, run_id, deadline, misses_to_fail
        self.next_step = 0
        self.actions, self.resps = {}, {}
        self.misses = 0
        self.dropped = 0
        self.last = None  # the last State published: published again when its step's inputs miss the deadline

    def publish(self, seed, block, trial, env, trial_step, x, **extra):
        s = dict(run_id=self.run_id, step=self.next_step, sim_time=self.next_step * self.c.dt, seed=seed, block=block,
                 trial=trial, trial_step=trial_step, trial_start=False, trial_end=False, terminal=False, terminal_reason="", run_end=False,
                 x=[x[0], x[1]], x_prev=[], u_prev=[], r_prev=0.0, xdot_prev=[], sub_environment=sub_environment_name(env))
        s.update(extra)
        self.link.publish(**s)
        self.last = s
        self.next_step += 1
        return s["step"]

    def _fits(self, m, k, values, size):
        """This run's, for a step being waited for, `size` finite values (else dropped and counted)."""
        ok = (m.run_id == self.run_id and k <= m.step < k + WINDOW and (size is None or len(values) == size)
              and all(math.isfinite(v) for v in values))
        self.dropped += not ok
        return ok

    def wait(self, k, want_action):
        """Action(k) (when wanted) and Responsibility(k): (u or None, lambda_c). After each missed
        deadline State(k) is published again (the learners answer with their last messages: the
        C++ plants' StepDeadline); after misses_to_fail misses in a row, Failed."""
        end, in_a_row = time.monotonic() + self.deadline, 0
        while True:
            if k in self.resps and (not want_action or k in self.actions):
                break
            left = end - time.monotonic()
            if left <= 0:
                self.misses += 1
                in_a_row += 1
                missing = " and ".join(n for n, gone in (("action", want_action and k not in self.actions),
                                                        ("rl/responsibility", k not in self.resps)) if gone)
                what = (f"step {k}: {missing} missed the {self.deadline:g} s deadline ({in_a_row} in a row of at most "
                        f"{self.misses_to_fail}, {self.misses} misses)")
                if in_a_row >= self.misses_to_fail:
                    raise Failed(what + "; ending the run (their publishers are gone or frozen)")
                print(f"python plant: {what}; publishing State({k}) again", file=sys.stderr)
                self.link.publish(**self.last)
                end = time.monotonic() + self.deadline
                continue
            actions, resps = self.link.poll(min(left, 0.1))
            for a in actions:
                if self._fits(a, k, list(a.u), 1):
                    self.actions[a.step] = list(a.u)
            for r in resps:
                if self._fits(r, k, list(r.responsibility), self.c.rl_modules):
                    self.resps[r.step] = list(r.responsibility)
        u, lam = self.actions.pop(k, None), self.resps.pop(k)
        for d in (self.actions, self.resps):
            for old in [s for s in d if s < k]:
                del d[old]
        return u, lam

    def run(self):
        c = self.c
        trials = []
        last_seed = c.first_seed + c.seeds - 1
        for seed in range(c.first_seed, c.first_seed + c.seeds):
            for n in range(c.blocks * c.trials_per_block):
                block, trial = n // c.trials_per_block + 1, n % c.trials_per_block + 1
                env = sub_environment_of_block(block)
                mu = c.frictions[env % 2]
                p, v = initial_state(c, seed, n)
                rec = dict(seed=seed, block=block, trial=trial, env=env, steps=0, cumulative_reward=0.0,
                           mean_lambda_c=[0.0] * c.rl_modules)
                k = self.publish(seed, block, trial, env, 0, (p, v), trial_start=True)
                for i in range(c.steps_per_trial):
                    u, lam = self.wait(k, True)
                    u = clip_force(c, u[0])
                    for j in range(c.rl_modules):
                        rec["mean_lambda_c"][j] += lam[j]
                    r = reward(c, env, p, u)
                    rec["cumulative_reward"] += r * c.dt
                    p1, v1 = step(c, p, v, u, mu)
                    rec["steps"] += 1
                    end = i + 1 == c.steps_per_trial
                    k = self.publish(seed, block, trial, env, rec["steps"], (p1, v1), x_prev=[p, v], u_prev=[u], r_prev=r,
                                     xdot_prev=[(p1 - p) / c.dt, (v1 - v) / c.dt], trial_end=end,
                                     run_end=end and seed == last_seed and n + 1 == c.blocks * c.trials_per_block)
                    p, v = p1, v1
                self.wait(k, False)  # the final transition's TD error, learned from by the rl component
                rec["mean_lambda_c"] = [x / rec["steps"] for x in rec["mean_lambda_c"]]
                trials.append(rec)
        return trials


def main(argv=None):
    ap = argparse.ArgumentParser(description="The point mass as an external plant over DDS (README 'Adding your own plant').")
    ap.add_argument("--config", default=str(HERE / "point_mass.yaml"), help="experiment YAML (default: point_mass.yaml beside this file)")
    ap.add_argument("--out", required=True, help="output folder for trials.csv and summary.json")
    ap.add_argument("--domain", type=int, default=0, help="DDS domain id (default 0)")
    ap.add_argument("--namespace", default="point_mass", help="the run's namespace (the launch file's run.namespace)")
    ap.add_argument("--run-id", default="point_mass", help="State.run_id (default: the namespace, as the launch files do)")
    ap.add_argument("--seeds", type=int, default=0, help="number of seeds (default: the experiment file's)")
    ap.add_argument("--first-seed", type=int, default=-1, help="first seed (default: the experiment file's)")
    ap.add_argument("--action-deadline", type=float, default=5.0, help="seconds to wait for Action(k) (default 5)")
    ap.add_argument("--deadline-misses-to-fail", type=int, default=12,
                    help="missed deadlines in a row after which the run has failed (default 12)")
    ap.add_argument("--state-readers", type=int, default=4, help="learners that must read State before the start (default 4)")
    ap.add_argument("--ready-timeout", type=float, default=60.0, help="seconds to wait for the learners (default 60)")
    args = ap.parse_args(argv)
    try:
        c = Config(args.config)
        if (args.seeds < 0 or args.action_deadline <= 0 or args.state_readers < 1 or not 0 <= args.domain <= 232
                or args.deadline_misses_to_fail < 1):
            raise InputError("--seeds, --action-deadline, --deadline-misses-to-fail, --state-readers or --domain out of range")
        if args.seeds:
            c.seeds = args.seeds
        if args.first_seed >= 0:
            c.first_seed = args.first_seed
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
    except (InputError, OSError) as e:
        print(f"python plant: {e}", file=sys.stderr)
        return 2
    try:
        link = CycloneLink(args.namespace, args.domain)
    except ImportError as e:
        print(f"python plant: the cyclonedds package is not importable ({e}): pip install cyclonedds, or use build/venv",
              file=sys.stderr)
        return 2
    ready_by = time.monotonic() + args.ready_timeout
    while not link.ready(args.state_readers):
        if time.monotonic() > ready_by:
            print(f"python plant: the learners did not match within {args.ready_timeout:g} s", file=sys.stderr)
            return 1
        time.sleep(0.01)
    print(f"python plant: ready on domain {args.domain}, namespace '{args.namespace}'", file=sys.stderr)
    plant = Plant(c, link, args.run_id, args.action_deadline, args.deadline_misses_to_fail)
    t0 = time.monotonic()
    try:
        trials = plant.run()
    except Failed as e:
        print(f"python plant: {e}", file=sys.stderr)
        return 1
    link.close()
    write_trials(out, c, trials)
    steps = sum(t["steps"] for t in trials)
    write_atomically(out / "summary.json",
                     '{"trials": %d, "control_steps": %d, "deadline_misses": %d}\n' % (len(trials), steps, plant.misses))
    print(f"python plant: wrote {out} ({len(trials)} trials, {steps} steps in {time.monotonic() - t0:.1f} s, "
          f"{plant.misses} deadline misses, {plant.dropped} messages dropped that did not fit the run)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
