"""Message types for writing: rosbags' standard stores plus custom definitions."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ..recording.typesys import rosbags_type_name

_NUMERIC_DTYPES = {
    "bool": "bool",
    "byte": "uint8",
    "char": "uint8",
    "octet": "uint8",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "float32": "float32",
    "float64": "float64",
}


class TypeRegistry:
    """Message types for writing: a standard set plus custom definitions.

    Args:
        ros_version: 1 (Noetic types, ROS1 serialisation) or 2 (latest ROS2, CDR).
        custom: ``{type name: .msg text}`` for types outside the standard set
            (franka_msgs, and ``tf2_msgs/TFMessage`` which Noetic's store lacks).
    """

    def __init__(self, ros_version: Literal[1, 2], custom: dict[str, str] | None = None) -> None:
        self.ros_version = ros_version
        self.store = get_typestore(Stores.ROS1_NOETIC if ros_version == 1 else Stores.LATEST)
        types: dict[str, Any] = {}
        for name, text in (custom or {}).items():
            types.update(get_types_from_msg(text, rosbags_type_name(name)))
        if types:
            self.store.register(types)

    def fullname(self, msgtype: str) -> str:
        """The registry's name for ``msgtype``."""
        return rosbags_type_name(msgtype)

    def definition(self, msgtype: str) -> tuple[str, str]:
        """Concatenated .msg definition of ``msgtype`` and its hash (md5 for ROS1, RIHS01 for ROS2)."""
        name = self.fullname(msgtype)
        text, md5 = self.store.generate_msgdef(name, ros_version=self.ros_version)
        if self.ros_version == 2:
            return text, self.store.hash_rihs01(name)
        return text, md5

    def build(self, msgtype: str, fields: dict[str, Any]) -> Any:
        """A message object of ``msgtype`` from nested dicts (missing fields are zero)."""
        return self._build_struct(self.fullname(msgtype), fields)

    def serialize(self, msgtype: str, fields: dict[str, Any]) -> bytes:
        """Serialise nested dicts as ``msgtype`` (ROS1 or little-endian CDR)."""
        name = self.fullname(msgtype)
        message = self._build_struct(name, fields)
        if self.ros_version == 1:
            return bytes(self.store.serialize_ros1(message, name))
        return bytes(self.store.serialize_cdr(message, name))

    def _build_struct(self, name: str, fields: dict[str, Any]) -> Any:
        msgdef = self.store.get_msgdef(name)
        kwargs = {
            fname: self._build_field(desc, fields.get(fname.rstrip("_")))
            for fname, desc in msgdef.fields
        }
        return msgdef.cls(**kwargs)

    def _build_field(self, desc: Any, value: Any) -> Any:  # noqa: PLR0911 - one return per field kind
        kind, detail = desc
        kind = int(kind)
        if kind == 1:  # BASE
            base = detail[0]
            if base == "string":
                return "" if value is None else str(value)
            if value is None:
                return False if base == "bool" else 0
            return value
        if kind == 2:  # NAME
            return self._build_struct(detail, value or {})
        subdesc, length = detail
        subkind = int(subdesc[0])
        items = [] if value is None else list(value)
        if subkind == 1 and subdesc[1][0] != "string":
            dtype = _NUMERIC_DTYPES[subdesc[1][0]]
            if kind == 3 and not items:  # ARRAY: fixed length
                return np.zeros(length, dtype=dtype)
            return np.asarray(items, dtype=dtype)
        if kind == 3 and not items:
            items = [None] * length
        return [self._build_field(subdesc, item) for item in items]
