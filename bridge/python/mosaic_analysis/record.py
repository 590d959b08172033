"""`record`: a live subscriber writing the recorder's trials.csv from trial_summary.

The topic is transient-local with a depth of 1000 (the lockstep_log QoS
profile), so `record` may join after the run has started and still gets the
last 1000 trials; started before the run, it gets every trial. The file is written when the run's writers are
gone (or no trial arrived for --idle seconds, or on Ctrl-C, or after --trials), beside its final name and renamed into
place; rows are sorted by seed, block and trial and formatted as the C++
recorder formats them, so a complete recording equals its trials.csv byte for byte.
"""
import time
from pathlib import Path

from . import live, results, topics


def run(args, out) -> int:
    try:
        source = live.open_source(args.via, args.namespace, args.domain, args.transport)
    except live.LiveError as e:
        return live.fail(e)
    rows = {}
    modules = [0]

    last = [time.monotonic()]

    def on_trial(m):
        last[0] = time.monotonic()
        rows[(int(m.seed), int(m.block), int(m.trial))] = results.trial_row(m)
        modules[0] = len(m.mean_lambda_c)

    sub = source.subscribe(topics.TRIAL_SUMMARY, "TrialSummary", True, on_trial)
    print("record: %s, namespace '%s', domain %d -> %s" % (source.name, args.namespace, args.domain, args.out), file=out, flush=True)
    start = time.monotonic()
    seen = False
    try:
        while True:
            source.spin_once(0.02)
            writers = source.matched_writers(sub)
            if writers > 0 and not seen:
                last[0] = time.monotonic()
            seen |= writers > 0
            idle = seen and args.idle and time.monotonic() - last[0] > args.idle
            if (seen and writers == 0) or idle:
                source.spin_once(0.05)
                break
            if args.trials and len(rows) >= args.trials:
                break
            if not seen and args.wait and time.monotonic() - start > args.wait:
                print("record: no run found in %.0f s" % args.wait, file=out, flush=True)
                return 1
    except KeyboardInterrupt:
        pass
    finally:
        source.close()
    if not rows:
        print("record: no trials received; nothing written", file=out, flush=True)
        return 1
    text = ",".join(results.trials_header(modules[0])) + "\n"
    text += "".join(",".join(rows[k]) + "\n" for k in sorted(rows))
    path = Path(args.out)
    if path.is_dir() or not path.suffix:
        path = path / "trials.csv"
    results.write_atomic(path, text)
    print("record: wrote %s (%d trials)" % (path, len(rows)), file=out, flush=True)
    return 0
