"""Decoding messages from the definitions stored in a recording: one decoder factory per
message encoding (:data:`DECODERS`), the seam where another encoding would be added.

The only reader module that imports rosbags' type system. Each distinct
definition gets its own typestore, so one connection with a bad or
conflicting definition never stops the others from decoding (rosbags'
AnyReader refuses the whole bag in that case).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import lru_cache
from typing import Any, Literal

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from .base import Codec, Decoder, DefinitionError, format_problem
from .columns import Layout, LayoutError, compile_layout, message_fields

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


@lru_cache(maxsize=1)
def _empty_store() -> Any:
    return get_typestore(Stores.EMPTY)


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


class _Definitions:
    """The types one stored definition declares, as rosbags parses them (``fielddefs``, what
    the columnar layout reads); rosbags' typestore, which generates a class and thirteen
    (de)serialisers per type, is made only when a message is decoded one by one."""

    def __init__(self, types: dict[str, Any]) -> None:
        self._types = types
        # An empty typestore still knows builtin_interfaces' Time and Duration (ROS1's
        # ``time`` and ``duration``).
        self.fielddefs = {**_empty_store().fielddefs, **types}
        self._store: Any = None

    def _typestore(self) -> Any:
        if self._store is None:
            self._store = get_typestore(Stores.EMPTY)
            self._store.register(self._types)
        return self._store

    def deserialize_ros1(self, raw: bytes | memoryview, typename: str) -> Any:
        return self._typestore().deserialize_ros1(raw, typename)

    def deserialize_cdr(self, raw: bytes | memoryview, typename: str) -> Any:
        return self._typestore().deserialize_cdr(raw, typename)


@lru_cache(maxsize=256)
def _store_from_definition(fullname: str, fmt: DefinitionFormat, text: str) -> _Definitions:
    try:
        definitions = _Definitions(_parse(fullname, fmt, text))
        # Resolves every nested type now, so a missing dependency fails here and not on
        # the first message.
        _resolve(definitions, fullname)
    except Exception as err:
        raise DefinitionError(format_problem(err)) from err
    return definitions


def _resolve(store: Any, typename: str) -> None:
    """Raise ``KeyError`` naming the first type that ``typename`` uses and ``store`` lacks."""
    pending, seen = [typename], set()
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        for _, desc in message_fields(store, name):
            element = desc[1][0] if desc[0].name in ("ARRAY", "SEQUENCE") else desc
            if element[0].name == "NAME":
                pending.append(element[1])


@lru_cache(maxsize=256)
def _layout(store: Any, fullname: str, encoding: Encoding) -> Layout | None:
    try:
        return compile_layout(store, fullname, encoding)
    except LayoutError:
        return None


def _codec(store: Any, fullname: str, encoding: Encoding) -> Codec:
    return Codec(_bind(store, fullname, encoding), lambda: _layout(store, fullname, encoding))


def _bind(store: Any, fullname: str, encoding: Encoding) -> Decoder:
    if encoding == "ros1":

        def decode_ros1(raw: bytes | memoryview) -> Any:
            return store.deserialize_ros1(raw, fullname)

        return decode_ros1

    def decode_cdr(raw: bytes | memoryview) -> Any:
        return store.deserialize_cdr(raw, fullname)

    return decode_cdr


def make_codec(
    msgtype: str, encoding: Encoding, fmt: DefinitionFormat, text: str
) -> tuple[Codec, str | None]:
    """Build the decoder (and the columnar layout) of messages of ``msgtype``.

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
        ``(codec, note)``; ``note`` is None when the recording's own
        definition was used.

    Raises:
        DefinitionError: Neither the recording's nor a standard definition works.
    """
    fullname = rosbags_type_name(msgtype)
    problem = "the recording has no definition for it"
    if text.strip() and fmt:
        try:
            return _codec(_store_from_definition(fullname, fmt, text), fullname, encoding), None
        except DefinitionError as err:
            problem = f"its definition in the recording cannot be parsed ({err})"
    store = _builtin_store(encoding)
    if fullname in store.fielddefs:
        return _codec(store, fullname, encoding), f"{problem}; using the standard definition"
    msg = f"{problem}, and {msgtype} is not a standard type"
    raise DefinitionError(msg)


#: Schema encodings (MCAP's, the Foxglove WebSocket protocol's) to the definition format.
SCHEMA_FORMATS: dict[str, DefinitionFormat] = {
    "ros2msg": "msg",
    "ros1msg": "msg",
    "ros2idl": "idl",
}

#: Builds the codec of one message type from its stored definition:
#: ``(msgtype or None when there is no schema, definition format, definition text)``.
DecoderFactory = Callable[[str | None, DefinitionFormat, str], tuple[Codec, str | None]]


def _json_decode(raw: bytes | memoryview) -> Any:
    return json.loads(bytes(raw))


def _json(msgtype: str | None, fmt: DefinitionFormat, text: str) -> tuple[Codec, str | None]:
    """JSON messages carry their field names: no schema is needed."""
    return Codec(_json_decode), None


def _ros(encoding: Encoding) -> DecoderFactory:
    def factory(msgtype: str | None, fmt: DefinitionFormat, text: str) -> tuple[Codec, str | None]:
        if not msgtype:
            msg = "the channel has no schema, so its message type is unknown"
            raise DefinitionError(msg)
        return make_codec(msgtype, encoding, fmt, text)

    return factory


#: Message encoding (the containers' names) to its decoder factory.
DECODERS: dict[str, DecoderFactory] = {"cdr": _ros("cdr"), "ros1": _ros("ros1"), "json": _json}


def codec_for(
    encoding: str, msgtype: str | None, fmt: DefinitionFormat, text: str
) -> tuple[Codec, str | None]:
    """The codec of messages in ``encoding`` (see :data:`DECODERS`) and an optional note.

    Raises:
        DefinitionError: The encoding is not one lira reads, or the definition does not work.
    """
    factory = DECODERS.get(encoding)
    if factory is None:
        names = list(DECODERS)
        known = ", ".join(names[:-1]) + " and " + names[-1]
        msg = f"message encoding {encoding!r} is not supported (lira reads {known})"
        raise DefinitionError(msg)
    return factory(msgtype, fmt, text)
