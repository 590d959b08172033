"""mosaic_analysis: the paper's figures and report.md from mosaic-mr results folders.

    python3 -m mosaic_analysis plot DIR   Figures 3-7 (pendulum) or 10-11 (walker) and report.md

It reads the files the runs write (trials.csv, blocks.csv, modules.json,
summary.json, trajectory.csv) and needs no DDS; the live tools (monitor,
record) are the package mosaic_dds in bridge/python.
"""

__all__ = ["paper", "plot", "results", "walker_plot"]
