"""Command line: python3 -m mosaic_dds {monitor,record,topics} ..."""
import argparse
import sys


def _live_options(p):
    p.add_argument("--namespace", default="pendulum", help="the run's namespace (launch file run.namespace; default pendulum)")
    p.add_argument("--domain", type=int, default=0, help="DDS domain id (default 0)")
    p.add_argument("--via", default="auto", choices=["auto", "rclpy", "cyclonedds"],
                   help="live path: rclpy when importable, else the cyclonedds package (default auto)")
    p.add_argument("--transport", default="loopback", choices=["loopback", "lan"],
                   help="cyclonedds discovery: loopback unicast (default, as every mosaic-mr test) or the vendor's multicast "
                        "defaults; CYCLONEDDS_URI, when set, wins")
    p.add_argument("--wait", type=float, default=30.0, help="give up after this many seconds without a run (0: never)")
    p.add_argument("--trials", type=int, default=0, help="stop after this many trial summaries (0: at the run's end)")
    p.add_argument("--idle", type=float, default=10.0,
                   help="the run has ended when nothing arrived for this many seconds (0: only when its writers are gone)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m mosaic_dds", description="Watch mosaic-mr runs over DDS.")
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("monitor", help="live table of a running experiment")
    _live_options(m)
    m.add_argument("--interval", type=float, default=1.0, help="seconds between status blocks (default 1)")
    m.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: at the run's end)")
    m.add_argument("--plot", action="store_true", help="also draw lambda_c per RL module live (needs matplotlib and a display)")
    r = sub.add_parser("record", help="live subscriber writing the recorder's trials.csv")
    _live_options(r)
    r.add_argument("--out", required=True, help="output file, or a folder to put trials.csv in")
    sub.add_parser("topics", help="the topic table (idl/topics.yaml) as the README's markdown table")
    args = ap.parse_args(argv)
    if args.command == "monitor":
        from . import monitor

        return monitor.run(args, sys.stdout)
    if args.command == "record":
        from . import record

        return record.run(args, sys.stdout)
    from . import topics

    sys.stdout.write(topics.markdown())
    return 0
