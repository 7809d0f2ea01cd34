"""Opening bags with rosbags' AnyReader; errors that say what to do; the bag's fingerprint."""
import hashlib
import os
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.typesys import Stores, get_typestore

from .errors import BagInputError

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
NAVSATFIX = "sensor_msgs/msg/NavSatFix"
IMU = "sensor_msgs/msg/Imu"
QUATERNION = "geometry_msgs/msg/QuaternionStamped"
ROS2_STORE = Stores.ROS2_HUMBLE


def is_ros1(path):
    return Path(path).suffix == ".bag"


def typestore_for(path):
    """ROS1 bags carry ROS1 definitions (Noetic); reading them with a ROS2 store breaks e.g.
    CompressedImage. The store only matters for bags without embedded definitions."""
    return get_typestore(Stores.ROS1_NOETIC if is_ros1(path) else ROS2_STORE)


def open_bag(path):
    p = Path(path)
    if not p.exists():
        raise BagInputError(f"{path}: bag does not exist")
    if p.is_file() and p.suffix not in (".bag", ".mcap", ".db3"):
        raise BagInputError(f"{path}: not a ROS bag (expected a ROS1 .bag file, a bare .mcap file "
                            "or a ROS2 bag folder with metadata.yaml)")
    if p.is_dir() and not (p / "metadata.yaml").exists():
        raise BagInputError(f"{path}: ROS2 bag folder without metadata.yaml; recreate it with "
                            f"`ros2 bag reindex {path}` (ROS2 tools), or pass the .mcap/.db3 file")
    try:
        reader = AnyReader([p], default_typestore=typestore_for(path))
        reader.open()
    except AnyReaderError as e:
        text = " ".join(str(a) for a in e.args)
        if "not indexed" in text or "index looks damaged" in text:
            raise BagInputError(
                f"{path}: the ROS1 bag has no valid index ({text}); this happens when the recorder "
                f"was killed before closing the bag. Reindex it with `rosbag reindex {path}` "
                "(ROS1 tools; it keeps the original as *.orig.bag) and import the reindexed bag"
            ) from None
        raise BagInputError(f"{path}: cannot read the bag: {text}") from None
    except (OSError, ValueError, KeyError) as e:
        raise BagInputError(f"{path}: cannot read the bag: {e}") from None
    return reader


def topic_table(reader):
    """'/a (sensor_msgs/msg/Image, 10 msgs), ...' for error messages."""
    parts = [f"{t} ({i.msgtype}, {i.msgcount} msgs)" for t, i in sorted(reader.topics.items())]
    return ", ".join(parts) if parts else "none"


def fingerprint(path):
    """(name, size in bytes, sha256 of the first MiB). For a ROS2 folder: the sum of its files'
    sizes and the hash of the first MiB of its first storage file (sorted by name)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.is_file() and f.name != "metadata.yaml")
        size = sum(os.path.getsize(f) for f in p.iterdir() if f.is_file())
        first = files[0] if files else None
    else:
        size, first = os.path.getsize(p), p
    h = hashlib.sha256()
    if first is not None:
        with open(first, "rb") as f:
            h.update(f.read(1 << 20))
    return p.name, size, h.hexdigest()
