"""Command line: python3 -m mosaic_analysis plot ..."""
import argparse
import sys


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m mosaic_analysis", description="Analyse mosaic-mr results folders.")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plot", help="the paper's figures and report.md from a results folder")
    p.add_argument("folder", help="a results folder, or a --study folder holding several")
    p.add_argument("--out", help="where to write the PNGs and report.md (default: the folder)")
    p.add_argument("--seed", type=int, default=0, help="the seed shown in Figures 3, 4a and 7a (default 0)")
    p.add_argument("--reference", help="reference.json of `mosaic reference pendulum` (default: FOLDER/../reference/reference.json if present)")
    args = ap.parse_args(argv)
    from . import plot

    return plot.run(args, sys.stderr)
