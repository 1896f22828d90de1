"""Reading fields of decoded messages: objects with ROS field names (rosbags) or dicts (JSON)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray


def get(msg: Any, name: str) -> Any:
    """Field ``name`` of a message object or dict, None when it has none."""
    if isinstance(msg, dict):
        return msg.get(name)
    return getattr(msg, name, None)


def stamp_seconds(stamp: Any) -> float:
    """Seconds of a ROS1/ROS2/Foxglove time (``sec``/``secs`` + ``nanosec``/``nsec``/``nsecs``)."""
    if stamp is None:
        return 0.0
    if isinstance(stamp, (int, float)):
        return float(stamp)
    sec = get(stamp, "sec")
    if sec is None:
        sec = get(stamp, "secs")
    nsec = get(stamp, "nanosec")
    if nsec is None:
        nsec = get(stamp, "nsec")
    if nsec is None:
        nsec = get(stamp, "nsecs")
    return float(sec or 0) + float(nsec or 0) * 1e-9


def number(value: Any, default: float = 0.0) -> float:
    """``value`` as a float, ``default`` when it is missing."""
    return default if value is None else float(value)


def xyz(vec: Any) -> tuple[float, float, float]:
    """``x y z`` of a Point or Vector3 (missing fields are 0)."""
    return number(get(vec, "x")), number(get(vec, "y")), number(get(vec, "z"))


def xyzw(quat: Any) -> tuple[float, float, float, float]:
    """``x y z w`` of a Quaternion (a missing w is 1)."""
    return (*xyz(quat), number(get(quat, "w"), 1.0))


def header(msg: Any) -> tuple[float, str]:
    """Stamp and frame id of a message's header (Foxglove: ``timestamp`` and ``frame_id``)."""
    head = get(msg, "header")
    if head is None:
        return stamp_seconds(get(msg, "timestamp")), str(get(msg, "frame_id") or "")
    return stamp_seconds(get(head, "stamp")), str(get(head, "frame_id") or "")


def stamp_columns(columns: dict[str, np.ndarray], prefix: str) -> FloatArray:
    """Seconds of the ``(m, k)`` time columns ``{prefix}.sec`` and ``{prefix}.nanosec``."""
    sec = columns[f"{prefix}.sec"].astype(np.float64)
    return sec + columns[f"{prefix}.nanosec"].astype(np.float64) * 1e-9


def time_paths(prefix: str) -> tuple[str, str]:
    """The columns of a time field (ROS1 ``time`` reads as ROS2's ``sec`` and ``nanosec``)."""
    return f"{prefix}.sec", f"{prefix}.nanosec"


def choose_times(
    stamps: FloatArray | list[float], log_times: FloatArray | list[float]
) -> FloatArray:
    """Header stamps when every one is set, else log times."""
    stamp_array = np.asarray(stamps, dtype=np.float64)
    if len(stamp_array) and (stamp_array > 0).all():
        return stamp_array
    return np.asarray(log_times, dtype=np.float64)
