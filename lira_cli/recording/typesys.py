"""Decoding ROS1 and CDR messages from the definitions stored in a recording.

This is the only module that imports rosbags' type system. Each distinct
definition gets its own typestore, so one connection with a bad or
conflicting definition never stops the others from decoding (rosbags'
AnyReader refuses the whole bag in that case).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Literal

import numpy as np
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from .base import Decoder, DefinitionError, format_problem

Encoding = Literal["cdr", "ros1"]
DefinitionFormat = Literal["msg", "idl", ""]

_IDL_SEPARATOR = "=" * 80 + "\n"


def rosbags_type_name(msgtype: str) -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` to rosbags' ``pkg/msg/Name``."""
    parts = msgtype.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return msgtype.strip()


@lru_cache(maxsize=2)
def _builtin_store(encoding: Encoding) -> Any:
    return get_typestore(Stores.ROS1_NOETIC if encoding == "ros1" else Stores.LATEST)


def _parse(fullname: str, fmt: DefinitionFormat, text: str) -> dict[str, Any]:
    if fmt == "idl":
        types: dict[str, Any] = {}
        if text.startswith(_IDL_SEPARATOR + "IDL: "):
            for section in text.split(_IDL_SEPARATOR)[1:]:
                _, idl = section.split("\n", 1)
                types.update(get_types_from_idl(idl))
        else:
            types.update(get_types_from_idl(text))
        return types
    return dict(get_types_from_msg(text, fullname))


@lru_cache(maxsize=256)
def _decoder_from_definition(
    fullname: str, encoding: Encoding, fmt: DefinitionFormat, text: str
) -> Decoder:
    try:
        types = _parse(fullname, fmt, text)
        store = get_typestore(Stores.EMPTY)
        store.register(types)
        # Resolves every nested type now, so a missing dependency fails here
        # and not on the first message.
        store.get_msgdef(fullname)
    except Exception as err:
        raise DefinitionError(format_problem(err)) from err
    return _bind(store, fullname, encoding)


def _bind(store: Any, fullname: str, encoding: Encoding) -> Decoder:
    if encoding == "ros1":

        def decode_ros1(raw: bytes | memoryview) -> Any:
            return store.deserialize_ros1(raw, fullname)

        return decode_ros1

    def decode_cdr(raw: bytes | memoryview) -> Any:
        return store.deserialize_cdr(raw, fullname)

    return decode_cdr


def make_decoder(
    msgtype: str, encoding: Encoding, fmt: DefinitionFormat, text: str
) -> tuple[Decoder, str | None]:
    """Build a decoder for messages of ``msgtype``.

    The definition stored in the recording is used first. When it is missing,
    empty or unparseable, the standard definition of the type is used if the
    type is a standard one (Noetic for ROS1, the latest ROS2 distribution for
    CDR), with a note saying so.

    Args:
        msgtype: Type name, ROS1 (``pkg/Name``) or ROS2 (``pkg/msg/Name``).
        encoding: ``"ros1"`` or ``"cdr"``.
        fmt: ``"msg"``, ``"idl"``, or ``""`` when the recording has none.
        text: The definition text.

    Returns:
        ``(decoder, note)``; ``note`` is None when the recording's own
        definition was used.

    Raises:
        DefinitionError: Neither the recording's nor a standard definition works.
    """
    fullname = rosbags_type_name(msgtype)
    problem = "the recording has no definition for it"
    if text.strip() and fmt:
        try:
            return _decoder_from_definition(fullname, encoding, fmt, text), None
        except DefinitionError as err:
            problem = f"its definition in the recording cannot be parsed ({err})"
    store = _builtin_store(encoding)
    if fullname in store.fielddefs:
        return _bind(store, fullname, encoding), f"{problem}; using the standard definition"
    msg = f"{problem}, and {msgtype} is not a standard type"
    raise DefinitionError(msg)


# --- Writing (used by the simulator that makes the sample data) -------------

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
