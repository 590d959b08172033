"""mosaic_analysis: watch and analyse mosaic-mr runs from Python.

    python3 -m mosaic_analysis monitor   live table (and plot) of a running experiment
    python3 -m mosaic_analysis record    live subscriber writing the recorder's trials.csv
    python3 -m mosaic_analysis plot      the paper's figures and report.md from a results folder

The live commands use rclpy when it is importable (a ROS 2 install with the
mosaic_msgs interface package built from idl/), else the `cyclonedds` Python
package from PyPI, which needs no ROS install.
"""

__all__ = ["idl", "live", "monitor", "record", "plot", "results"]
