"""mosaic_dds: watch a running mosaic-mr experiment over DDS from Python.

    python3 -m mosaic_dds monitor   live table (and plot) of a running experiment
    python3 -m mosaic_dds record    live subscriber writing the recorder's trials.csv
    python3 -m mosaic_dds topics    the topic table (idl/topics.yaml) as markdown

The live commands use rclpy when it is importable (a ROS 2 install with the
mosaic_msgs interface package built from idl/), else the `cyclonedds` Python
package from PyPI, which needs no ROS install. The figures and report of a
finished run are the separate package mosaic_analysis (components/analysis).
"""

__all__ = ["idl", "live", "monitor", "record", "topics", "trials"]
