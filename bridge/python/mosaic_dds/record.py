"""`record`: a live subscriber writing the recorder's trials.csv from trial_summary.

The topic is transient-local with a depth of 1000 (the lockstep_log QoS
profile), so `record` may join after the run has started and still gets the
last 1000 trials; started before the run, it gets every trial. The file is written when the run's writers are
gone (or no trial arrived for --idle seconds, or on Ctrl-C, or after --trials), beside its final name and renamed into
place; rows are sorted by seed, block and trial and formatted as the C++
recorder formats them, so a complete recording equals its trials.csv byte for byte.
"""
from pathlib import Path

from . import live, topics, trials


def run(args, out) -> int:
    try:
        source = live.open_source(args.via, args.namespace, args.domain, args.transport)
    except live.LiveError as e:
        return live.fail(e)
    rows = {}
    modules = [0]
    watch = live.RunWatch(args.idle, args.wait)

    def on_trial(m):
        watch.heard()
        rows[(int(m.seed), int(m.block), int(m.trial))] = trials.trial_row(m)
        modules[0] = len(m.mean_lambda_c)

    sub = source.subscribe(topics.TRIAL_SUMMARY, "TrialSummary", True, on_trial)
    print("record: %s, namespace '%s', domain %d -> %s" % (source.name, args.namespace, args.domain, args.out), file=out, flush=True)
    try:
        while True:
            source.spin_once(0.02)
            end = watch.update(source.matched_writers(sub))
            if end == "absent":
                print("record: no run found in %.0f s" % args.wait, file=out, flush=True)
                return 1
            if end:
                source.spin_once(0.05)
                why = "the run's writers are gone" if end == "gone" else "nothing for %.0f s" % args.idle
                print("record: %s; %d trials received" % (why, len(rows)), file=out, flush=True)
                break
            if args.trials and len(rows) >= args.trials:
                break
    except KeyboardInterrupt:
        pass
    finally:
        source.close()
    if not rows:
        print("record: no trials received; nothing written", file=out, flush=True)
        return 1
    text = ",".join(trials.trials_header(modules[0])) + "\n"
    text += "".join(",".join(rows[k]) + "\n" for k in sorted(rows))
    path = Path(args.out)
    if path.is_dir() or not path.suffix:
        path = path / "trials.csv"
    trials.write_atomic(path, text)
    print("record: wrote %s (%d trials)" % (path, len(rows)), file=out, flush=True)
    return 0
