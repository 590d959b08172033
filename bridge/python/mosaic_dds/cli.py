"""Command line: python3 -m mosaic_analysis {monitor,record,plot} ..."""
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
    ap = argparse.ArgumentParser(prog="python3 -m mosaic_analysis", description="Watch and analyse mosaic-mr runs.")
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("monitor", help="live table of a running experiment")
    _live_options(m)
    m.add_argument("--interval", type=float, default=1.0, help="seconds between status blocks (default 1)")
    m.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: at the run's end)")
    m.add_argument("--plot", action="store_true", help="also draw lambda_c per RL module live (needs matplotlib and a display)")
    r = sub.add_parser("record", help="live subscriber writing the recorder's trials.csv")
    _live_options(r)
    r.add_argument("--out", required=True, help="output file, or a folder to put trials.csv in")
    p = sub.add_parser("plot", help="the paper's figures and report.md from a results folder")
    p.add_argument("folder", help="a results folder, or a --study folder holding several")
    p.add_argument("--out", help="where to write the PNGs and report.md (default: the folder)")
    p.add_argument("--seed", type=int, default=0, help="the seed shown in Figures 3, 4a and 7a (default 0)")
    args = ap.parse_args(argv)
    if args.command == "monitor":
        from . import monitor

        return monitor.run(args, sys.stdout)
    if args.command == "record":
        from . import record

        return record.run(args, sys.stdout)
    from . import plot

    return plot.run(args, sys.stderr)
