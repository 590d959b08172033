"""`monitor`: a live table of a running experiment (and a live plot if asked).

Follows state, the three responsibility topics (best effort: the monitor
never holds the run back) and trial_summary (reliable, transient-local: every
trial, or the last 1000 when it joins a run late). Prints a status block every --interval seconds and one `trial` line
per finished trial, with numbers exactly as published (repr), so a script can
compare them with the recorder's trials.csv. Ends when the run's writers are
gone (or nothing arrived for --idle seconds: a writer's goodbye can be lost,
and then its lease has to expire), after --trials trial summaries, after
--duration seconds, or on Ctrl-C.
"""
import time

from . import live, topics


class Monitor:
    def __init__(self, source, out, watch, plot=False):
        self.source = source
        self.out = out
        self.watch = watch
        self.latest = {}
        self.trials = 0
        self.new_trials = []
        self.plot = LivePlot() if plot else None
        self.subs = []
        for topic, type_name in topics.MONITORED:
            reliable = topic == topics.TRIAL_SUMMARY
            self.subs.append(source.subscribe(topic, type_name, reliable, self._callback(topic)))

    def _callback(self, topic):
        def on_message(m):
            self.latest[topic] = m
            self.watch.heard()
            if topic == topics.TRIAL_SUMMARY:
                self.trials += 1
                self.new_trials.append(m)
            if self.plot and topic == topics.RL_RESPONSIBILITY:
                self.plot.add(m)
        return on_message

    def writers(self) -> int:
        return sum(self.source.matched_writers(s) for s in self.subs)

    def print_trials(self):
        for m in self.new_trials:
            print("trial seed=%d block=%d trial=%d env=%s cumulative_reward=%r over_rotated=%d steps=%d deadline_misses=%d lambda_c=%s"
                  % (m.seed, m.block, m.trial, m.sub_environment, float(m.cumulative_reward), bool(m.over_rotated),
                     m.steps, m.deadline_misses, " ".join("%.3f" % v for v in m.mean_lambda_c)), file=self.out)
        self.new_trials.clear()

    def print_status(self):
        s = self.latest.get(topics.STATE)
        lines = []
        if s is not None:
            x = " ".join("%+.3f" % v for v in s.x)
            lines.append("step %d  t %.2f s  seed %d  block %d  trial %d  %s  x [%s]"
                         % (s.step, s.sim_time, s.seed, s.block, s.trial, s.sub_environment, x))
        for topic in (topics.REWARD_RESPONSIBILITY, topics.FORWARD_RESPONSIBILITY, topics.RL_RESPONSIBILITY):
            r = self.latest.get(topic)
            if r is None:
                continue
            lam = list(r.responsibility)
            top = max(range(len(lam)), key=lam.__getitem__) if lam else 0
            cells = "  ".join("%s %.2f" % (n, v) for n, v in zip(r.module_ids, lam))
            lines.append("%-8s step %-8d top %-5s %.3f | %s" % (r.layer, r.step, r.module_ids[top] if lam else "-",
                                                                lam[top] if lam else 0.0, cells))
        lines.append("trials received: %d" % self.trials)
        print("\n".join(lines), file=self.out, flush=True)


class LivePlot:
    """lambda_c per RL module over the last steps, redrawn once a second."""

    def __init__(self, window=2000):
        import matplotlib.pyplot as plt

        self.plt = plt
        plt.ion()
        self.fig, self.ax = plt.subplots(figsize=(8, 3))
        self.window = window
        self.steps, self.values, self.names = [], [], []
        self.last_draw = 0.0

    def add(self, m):
        self.steps.append(m.step)
        self.values.append(list(m.responsibility))
        self.names = list(m.module_ids)
        del self.steps[:-self.window], self.values[:-self.window]
        now = time.monotonic()
        if now - self.last_draw > 1.0:
            self.last_draw = now
            self.ax.clear()
            for k, name in enumerate(self.names):
                self.ax.plot(self.steps, [v[k] for v in self.values], label=name)
            self.ax.set(title="RL module responsibility (live)", xlabel="control step", ylabel="lambda_c", ylim=(-0.02, 1.02))
            self.ax.legend(loc="upper right")
            self.plt.pause(0.001)


def run(args, out) -> int:
    try:
        source = live.open_source(args.via, args.namespace, args.domain, args.transport)
    except live.LiveError as e:
        return live.fail(e)
    if args.plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return live.fail("--plot needs matplotlib (pip install matplotlib)")
    print("monitor: %s, namespace '%s', domain %d" % (source.name, args.namespace, args.domain), file=out, flush=True)
    watch = live.RunWatch(args.idle, args.wait)
    mon = Monitor(source, out, watch, plot=args.plot)
    start = last_status = time.monotonic()
    try:
        while True:
            source.spin_once(0.02)
            mon.print_trials()
            now = time.monotonic()
            if now - last_status >= args.interval:
                last_status = now
                mon.print_status()
            end = watch.update(mon.writers())
            if end == "absent":
                print("monitor: no run found in %.0f s (namespace '%s', domain %d)" % (args.wait, args.namespace, args.domain),
                      file=out, flush=True)
                return 1
            if end:
                source.spin_once(0.05)
                mon.print_trials()
                why = "the run's writers are gone" if end == "gone" else "nothing for %.0f s" % args.idle
                print("monitor: %s; %d trials received" % (why, mon.trials), file=out, flush=True)
                break
            if args.trials and mon.trials >= args.trials:
                break
            if args.duration and now - start > args.duration:
                break
    except KeyboardInterrupt:
        pass
    finally:
        mon.print_trials()
        source.close()
    return 0
