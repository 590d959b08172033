#!/usr/bin/env python3
"""dds_cost: what a distributed run costs on this host, each figure with its
baseline measured in the same run (README "Component runs").

  dds_cost.py step  [--dds cyclonedds,fastdds] [--repeats 3] [--launch FILE] [--transport T]
  dds_cost.py sweep [--dds cyclonedds] [--runs 10] [--transport T] [--cyclone-xml FILE]

step: the cost of one control step of a distributed run against its floor.
  Per repeat and vendor: a ping-pong of a State-sized sample between two
  processes (build/bin/mosaic_dds_probe ping/pong: one way = half the median
  round trip), then two `--quick --seeds 1` runs of the launch file whose
  quick schedules have 2 and 10 trials per block (--trials), then the
  ping-pong again. Per-step cost = (wall(long) - wall(short)) / (control
  steps(long) - control steps(short)),
  a control step being one State (a trial of `steps` transitions has steps + 1);
  the floor = hops x one-way latency (the mean of the two ping-pongs around
  the pair; with --transport ...shared_memory: true the probes use shared
  memory too). Also printed: the floor with a ping that waits for each
  answer in the executor's blocking wait, as every component does
  (mosaic_dds_probe ping --block), rather than polling for it. Prints every
  repeat and the medians. Start-up, pretraining (done
  once, before the timed runs, into a private modules folder) and shutdown
  cancel in the difference.
sweep: `--runs` distributed `--quick --seeds 1` runs side by side (seeds
  0..runs-1, one domain each), as the README's sweep command; prints wall
  time and the user and system CPU of every process of the sweep
  (getrusage of the waited-for children), and checks that the runs'
  trials.csv concatenated equal the library runner's `--quick --seeds runs`.

--transport T: a launch-file `run.transport` value written into a copy of the
launch file, e.g. `{profile: loopback, shared_memory: true}`; --cyclone-xml
FILE: run with CYCLONEDDS_URI=FILE (the vendor's own settings, which replace
the bridge's loopback profile: the file must then say loopback and unicast
itself). Traffic stays on 127.0.0.1 (README "Network: loopback only").
Exit status 0, or 1 when a run fails or the bytes differ.
"""
import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOPS = 4  # State -> forward, ForwardPrediction -> rl, RlCandidates -> arbiter, Action -> plant


def die(msg):
    print("dds_cost: " + msg, file=sys.stderr)
    sys.exit(1)


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime, r.ru_stime


def experiment_copy(src, trials_per_block, out):
    """The experiment file with quick_schedule.trials_per_block replaced (the one line that differs)."""
    text = open(src).read()
    m = re.search(r"(quick_schedule:[^\n]*\n(?:[ \t]+[^\n]*\n)*?[ \t]+trials_per_block:[ \t]*)(\d+)", text)
    if not m:
        die(src + ": no quick_schedule.trials_per_block")
    open(out, "w").write(text[: m.start(2)] + str(trials_per_block) + text[m.end(2):])


def launch_copy(src, transport, out):
    """The launch file with its parameters path made absolute and, when given, run.transport replaced."""
    base = os.path.dirname(os.path.abspath(src))
    lines = []
    for line in open(src):
        m = re.match(r"(\s+)(parameters|qos):\s*(\S+)(.*)", line)
        if m and not os.path.isabs(m.group(3)):
            line = "%s%s: %s%s\n" % (m.group(1), m.group(2), os.path.join(base, m.group(3)), m.group(4))
        if transport is not None and re.match(r"\s+transport:", line):
            line = re.match(r"(\s+)", line).group(1) + "transport: " + transport + "\n"
        lines.append(line)
    open(out, "w").write("".join(lines))


def control_steps(trials_csv):
    with open(trials_csv) as f:
        header = f.readline().strip().split(",")
        col = header.index("steps")
        return sum(int(row.split(",")[col]) + 1 for row in f if row.strip())


def run(cmd, env, log):
    """Runs cmd to the end; returns wall seconds. Dies with the log's tail if it fails."""
    t0 = time.monotonic()
    with open(log, "w") as f:
        rc = subprocess.call(cmd, env=env, stdout=f, stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    if rc != 0:
        tail = open(log).read()[-2000:]
        die("%s exited %d; its output ends:\n%s" % (" ".join(cmd), rc, tail))
    return wall


def ping_pong(build, vendor, domain, count, env, shared_memory, block=False):
    """One-way latency [us]: half the median round trip of a State sample between two probe processes
    (block: ping waits in the executor like a component instead of polling)."""
    probe = os.path.join(build, "bin", "mosaic_dds_probe")
    common = ["--dds", vendor, "--domain", str(domain), "--ns", "floor", "--timeout", "120"]
    if block:
        common.append("--block")
    if shared_memory:
        common.append("--shared-memory")
    pong = subprocess.Popen([probe, "pong"] + common, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        out = subprocess.run([probe, "ping"] + common + ["--count", str(count)], env=env, capture_output=True, text=True,
                             timeout=180)
    finally:
        try:
            pong.wait(timeout=20)
        except subprocess.TimeoutExpired:
            pong.terminate()
            pong.wait()
    m = re.search(r"round trip median ([\d.]+) us", out.stdout)
    if out.returncode != 0 or not m:
        die("ping-pong on %s failed: %s%s" % (vendor, out.stdout, out.stderr))
    return float(m.group(1)) / 2.0


def cmd_step(a, build, work, env):
    few, many = (int(x) for x in a.trials.split(","))
    exp2, exp10 = os.path.join(work, "trials%d.yaml" % few), os.path.join(work, "trials%d.yaml" % many)
    experiment_copy(a.experiment, few, exp2)
    experiment_copy(a.experiment, many, exp10)
    launch = os.path.join(work, "launch.yaml")
    launch_copy(a.launch, a.transport, launch)
    launcher = os.path.join(build, "bin", "mosaic_launch")
    vendors = a.dds.split(",")
    shared_memory = bool(a.transport and re.search(r"shared_memory:\s*true", a.transport))

    def once(vendor, exp, out):
        cmd = [launcher, launch, "--dds", vendor, "--quick", "--seeds", "1", "--config", exp, "--domain", str(a.domain),
               "--checkpoint-every", "0", "--out", out]
        return run(cmd, env, out + ".log")

    # Pretrain once per experiment file (the modules are keyed by its bytes), untimed.
    for exp in (exp2, exp10):
        once(vendors[0], exp, os.path.join(work, "warm"))
    rows = {v: [] for v in vendors}
    for rep in range(a.repeats):
        for vendor in vendors:
            one_way_before = ping_pong(build, vendor, a.domain + 1, a.count, env, shared_memory)
            blocking_before = ping_pong(build, vendor, a.domain + 1, a.count, env, shared_memory, True)
            out2, out10 = os.path.join(work, "%s-%d-%d" % (vendor, few, rep)), os.path.join(work, "%s-%d-%d" % (vendor, many, rep))
            w2 = once(vendor, exp2, out2)
            w10 = once(vendor, exp10, out10)
            one_way_after = ping_pong(build, vendor, a.domain + 1, a.count, env, shared_memory)
            blocking_after = ping_pong(build, vendor, a.domain + 1, a.count, env, shared_memory, True)
            steps = control_steps(os.path.join(out10, "trials.csv")) - control_steps(os.path.join(out2, "trials.csv"))
            step_us = (w10 - w2) / steps * 1e6
            one_way = (one_way_before + one_way_after) / 2.0
            ratio = step_us / (HOPS * one_way)
            blocking = (blocking_before + blocking_after) / 2.0
            rows[vendor].append((step_us, one_way, ratio, blocking, step_us / (HOPS * blocking)))
            print("%-10s repeat %d: %6.1f us per step (%.2f s - %.2f s over %d steps), one way %.1f us (%.1f, %.1f): "
                  "%.2fx of %d hops; blocking ping one way %.1f us: %.2fx" %
                  (vendor, rep + 1, step_us, w10, w2, steps, one_way, one_way_before, one_way_after, ratio, HOPS, blocking,
                   rows[vendor][-1][4]), flush=True)
    for vendor in vendors:
        r = rows[vendor]
        med = lambda i: statistics.median(x[i] for x in r)
        print("%-10s median of %d: %.1f us per step, one way %.1f us, ratio %.2fx (repeats %s); "
              "blocking ping one way %.1f us, ratio %.2fx" %
              (vendor, len(r), med(0), med(1), med(2), ", ".join("%.2f" % x[2] for x in r), med(3), med(4)))
    return 0


def sweep_once(a, launcher, launch, work, env, tag):
    """The runs side by side; returns (wall, user, system, outs)."""
    procs = []
    u0, s0 = children_cpu()
    t0 = time.monotonic()
    for i in range(a.runs):
        out = os.path.join(work, "%s-s%d" % (tag, i))
        cmd = [launcher, launch, "--dds", a.dds, "--quick", "--seeds", "1", "--first-seed", str(i), "--domain",
               str(a.domain + i), "--out", out]
        procs.append((subprocess.Popen(cmd, env=env, stdout=open(out + ".log", "w"), stderr=subprocess.STDOUT), out))
    failed = [out for p, out in procs if p.wait() != 0]
    wall = time.monotonic() - t0
    u1, s1 = children_cpu()
    if failed:
        die("runs failed: " + ", ".join(f + ".log" for f in failed))
    return wall, u1 - u0, s1 - s0, [out for p, out in procs]


def cmd_sweep(a, build, work, env):
    launch = os.path.join(work, "launch.yaml")
    launch_copy(a.launch, a.transport, launch)
    launcher = os.path.join(build, "bin", "mosaic_launch")
    # The library runner's file, and (untimed) the seeds' pretrained modules,
    # so the timed sweeps measure the runs alone.
    library = os.path.join(work, "library")
    run([os.path.join(build, "bin", "mosaic_pendulum"), "--config", a.experiment, "--quick", "--seeds", str(a.runs),
         "--jobs", "1", "--out", library], env, library + ".log")
    if not a.no_warm:
        sweep_once(a, launcher, launch, work, env, "warm")
    reference = open(os.path.join(library, "trials.csv"), "rb").read()
    label = a.dds + (", transport " + a.transport if a.transport else "") + \
        (", CYCLONEDDS_URI " + a.cyclone_xml if a.cyclone_xml else "")
    for rep in range(a.repeats):
        wall, user, system, outs = sweep_once(a, launcher, launch, work, env, "r%d" % rep)
        got = b""
        for i, out in enumerate(outs):
            data = open(os.path.join(out, "trials.csv"), "rb").read()
            got += data if i == 0 else data.split(b"\n", 1)[1]
        same = got == reference
        print("sweep of %d runs (%s) %d: wall %.1f s, CPU %.1f s (user %.1f s, system %.1f s: %.0f%%), trials.csv %s" %
              (a.runs, label, rep + 1, wall, user + system, user, system, 100.0 * system / max(user + system, 1e-9),
               "equal to the library runner's" if same else "DIFFERENT from the library runner's"), flush=True)
        if not same:
            die("the runs' trials.csv concatenated differ from " + os.path.join(library, "trials.csv"))
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mode", choices=["step", "sweep"])
    p.add_argument("--build", default=os.environ.get("MOSAIC_BUILD_DIR", os.path.join(ROOT, "build")))
    p.add_argument("--launch", default=os.path.join(ROOT, "launch_scripts", "pendulum_distributed.yaml"))
    p.add_argument("--experiment", default=os.path.join(ROOT, "launch_scripts", "pendulum.yaml"))
    p.add_argument("--dds", default=None, help="step: vendors, comma-separated (default cyclonedds,fastdds); sweep: one")
    p.add_argument("--repeats", type=int, default=3, help="step: pairs of runs per vendor; sweep: timed sweeps")
    p.add_argument("--count", type=int, default=5000, help="ping-pong round trips")
    p.add_argument("--trials", default="2,10", help="step: trials per block of the short and the long run (README: 2,10)")
    p.add_argument("--domain", type=int, default=40, help="step: the runs' domain (the ping-pong uses the next); sweep: the first")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--transport", default=None, help="run.transport for the launch file copy")
    p.add_argument("--cyclone-xml", default=None, help="CYCLONEDDS_URI for every process")
    p.add_argument("--no-warm", action="store_true", help="sweep: no untimed sweep first (modules already in MOSAIC_MODULES_DIR)")
    p.add_argument("--work", default=None, help="folder for outputs (default: a temporary one, removed)")
    a = p.parse_args()
    a.dds = a.dds or ("cyclonedds,fastdds" if a.mode == "step" else "cyclonedds")
    build = os.path.abspath(a.build)
    for b in ("mosaic_launch", "mosaic_container", "mosaic_dds_probe"):
        if not os.access(os.path.join(build, "bin", b), os.X_OK):
            die("no %s in %s/bin (launch_scripts/mosaic build)" % (b, build))
    work = os.path.abspath(a.work) if a.work else tempfile.mkdtemp(prefix="dds_cost.")
    os.makedirs(work, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("MOSAIC_MODULES_DIR", os.path.join(work, "modules"))
    env.pop("CYCLONEDDS_URI", None)
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    if a.cyclone_xml:
        env["CYCLONEDDS_URI"] = "file://" + os.path.abspath(a.cyclone_xml)
    rc = cmd_step(a, build, work, env) if a.mode == "step" else cmd_sweep(a, build, work, env)
    if not a.work:  # kept when a run failed (die exits before this), for its logs
        shutil.rmtree(work, ignore_errors=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
