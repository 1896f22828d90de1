"""An MCAP file walked record by record: for files without a summary or index, for a
damaged file read up to the damage, and for the header record (whose length field the
mcap library would trust).

Each chunk is inflated once and its CRC checked; a record that runs past the end of the
file, or a chunk that does not inflate or whose CRC does not match, is a
:class:`DamageError` that names the byte where it lies.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from typing import Any, BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Schema
from mcap.records import Message as McapMessage

from .base import bytes_left
from .codecs import decompress, decompress_prefix
from .signatures import MCAP_MAGIC

#: The bytes an MCAP file starts (and ends) with.
MAGIC = MCAP_MAGIC


class DamageError(Exception):
    """Where and how a file stops making sense."""


LINEAR_RECORDS = frozenset({Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE})


def parse_record(opcode: int, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    return McapMessage.read(stream, len(body))


def inner_records(data: bytes) -> Iterator[Any]:
    """Records packed in (the decompressed part of) a chunk; a cut last record is dropped."""
    pos = 0
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        end = pos + 9 + length
        if end > len(data):
            return
        if opcode in LINEAR_RECORDS:
            yield parse_record(opcode, data[pos + 9 : end])
        pos = end


def read_record(stream: BinaryIO) -> tuple[int, int, bytes, bool] | None:
    """``(offset, opcode, body, complete)`` of the next record; None at the end of the file."""
    offset = stream.tell()
    head = stream.read(9)
    if not head:
        return None
    if len(head) < 9:
        msg = f"the file ends in the middle of a record at byte {offset}"
        raise DamageError(msg)
    opcode, length = struct.unpack("<BQ", head)
    # A damaged length: read what the file holds, never allocate what it cannot.
    body = stream.read(min(length, bytes_left(stream)))
    return offset, opcode, body, len(body) == length


def chunk_data(offset: int, body: bytes, complete: bool) -> bytes:
    """The records of a chunk, decompressed and checked against its CRC.

    A chunk cut by the end of the file gives its complete compression blocks.
    """
    # start, end, uncompressed size and CRC, then the compression name and the records.
    (name_length,) = struct.unpack_from("<I", body, 28) if len(body) >= 32 else (None,)
    if name_length is None or len(body) < 32 + name_length + 8:
        msg = (
            f"the chunk at byte {offset} is too short to be one ({len(body)} bytes; damaged)"
            if complete
            else f"the file ends in the middle of a chunk at byte {offset}"
        )
        raise DamageError(msg)
    compression = body[32 : 32 + name_length].decode()
    records = body[32 + name_length + 8 :]
    if not complete:
        return decompress_prefix(records, compression)
    (uncompressed_size,) = struct.unpack_from("<Q", body, 16)
    data = decompress(records, compression, uncompressed_size)
    (crc,) = struct.unpack_from("<I", body, 24)
    if crc and zlib.crc32(data) != crc:
        msg = f"the chunk at byte {offset} is corrupt (its CRC does not match)"
        raise DamageError(msg)
    return data


def chunk_records(offset: int, body: bytes, complete: bool) -> Iterator[Any]:
    """The records of a chunk; a chunk cut by the end of the file gives its complete blocks."""
    yield from inner_records(chunk_data(offset, body, complete))
    if not complete:
        msg = f"the file ends in the middle of a chunk at byte {offset}"
        raise DamageError(msg)


def walk(stream: BinaryIO) -> Iterator[Any]:
    """Every schema, channel and message record of an MCAP stream, chunks opened."""
    stream.seek(len(MAGIC))
    while (record := read_record(stream)) is not None:
        offset, opcode, body, complete = record
        if opcode == Opcode.FOOTER:
            return
        if opcode == Opcode.CHUNK:
            yield from chunk_records(offset, body, complete)
        elif not complete:
            msg = f"the file ends in the middle of a record at byte {offset}"
            raise DamageError(msg)
        elif opcode in LINEAR_RECORDS:
            yield parse_record(opcode, body)
    msg = "the file ends without a footer"
    raise DamageError(msg)
