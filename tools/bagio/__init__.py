"""ROS bag (ROS1 .bag, ROS2 sqlite3/MCAP folders, bare .mcap) <-> stereocal session folders.

Run as `python -m bagio import|export ...` with tools/ on sys.path (the stereocal CLI's
`import-bag` and `export-bag` do that). Reading and writing go through rosbags
(rosbags.highlevel.AnyReader, rosbags.rosbag1.Writer, rosbags.rosbag2.Writer).
"""

VERSION = "0.1.0"
