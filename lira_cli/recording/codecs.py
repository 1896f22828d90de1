"""Decompressing what is left of a cut chunk, for reading damaged recordings up to the damage."""

from __future__ import annotations

import bz2

import lz4.frame
import zstandard


def decompress_prefix(data: bytes, compression: str) -> bytes:
    """As much of a compressed chunk as ``data`` (possibly cut short) holds.

    Args:
        data: The compressed bytes, complete or cut anywhere.
        compression: ``""``/``"none"``, ``"zstd"``, ``"lz4"`` (frame format) or ``"bz2"``.

    Raises:
        ValueError: Unknown compression.
    """
    if compression in ("", "none"):
        return data
    if compression == "zstd":
        return bytes(zstandard.ZstdDecompressor().decompressobj().decompress(data))
    if compression == "lz4":
        return bytes(lz4.frame.LZ4FrameDecompressor().decompress(data))
    if compression == "bz2":
        return bz2.BZ2Decompressor().decompress(data)
    msg = f"unknown chunk compression {compression!r}"
    raise ValueError(msg)
