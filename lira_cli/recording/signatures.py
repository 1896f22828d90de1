"""The bytes each container starts with: how a recording is recognised before its adapter,
and the container library it imports, is loaded."""

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
#: Any ROS1 bag version: the adapter says which versions it reads.
ROSBAG1_PREFIX = b"#ROSBAG V"
SQLITE_MAGIC = b"SQLite format 3\x00"
