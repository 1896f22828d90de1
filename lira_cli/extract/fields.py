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


def xyz(vec: Any) -> tuple[float, float, float]:
    """``x y z`` of a Point or Vector3 (missing fields are 0)."""
    return (
        float(get(vec, "x") or 0.0),
        float(get(vec, "y") or 0.0),
        float(get(vec, "z") or 0.0),
    )


def xyzw(quat: Any) -> tuple[float, float, float, float]:
    """``x y z w`` of a Quaternion (a missing w is 1)."""
    w = get(quat, "w")
    return (*xyz(quat), float(1.0 if w is None else w))


def header(msg: Any) -> tuple[float, str]:
    """Stamp and frame id of a message's header (Foxglove: ``timestamp`` and ``frame_id``)."""
    head = get(msg, "header")
    if head is None:
        return stamp_seconds(get(msg, "timestamp")), str(get(msg, "frame_id") or "")
    return stamp_seconds(get(head, "stamp")), str(get(head, "frame_id") or "")


def choose_times(stamps: list[float], log_times: list[float]) -> FloatArray:
    """Header stamps when every one is set, else log times."""
    stamp_array = np.asarray(stamps, dtype=np.float64)
    if len(stamp_array) and (stamp_array > 0).all():
        return stamp_array
    return np.asarray(log_times, dtype=np.float64)
