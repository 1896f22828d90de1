"""Every chunk and message decompression of the recording formats, written once.

Compression names are the containers' own: ``""``/``"none"``, ``"zstd"``,
``"lz4"`` (the LZ4 frame format) and ``"bz2"``. Each function raises the
codec's own error on damaged data; adapters turn that into damage.
"""

from __future__ import annotations

import bz2

import lz4.frame
import zstandard


def _unknown(compression: str) -> ValueError:
    return ValueError(f"unknown chunk compression {compression!r}")


def decompress(data: bytes, compression: str, size: int | None = None) -> bytes:
    """A whole compressed chunk or message.

    Args:
        data: The compressed bytes.
        compression: The container's name of the codec.
        size: The uncompressed size when the container records it (zstd
            frames without a content size need it, or are streamed).

    Raises:
        ValueError: Unknown compression.
    """
    if compression in ("", "none"):
        return data
    if compression == "zstd":
        if size is not None:
            return bytes(zstandard.ZstdDecompressor().decompress(data, max_output_size=size))
        return bytes(zstandard.ZstdDecompressor().decompressobj().decompress(data))
    if compression == "lz4":
        return bytes(lz4.frame.decompress(data))
    if compression == "bz2":
        return bz2.decompress(data)
    raise _unknown(compression)


def decompress_prefix(data: bytes, compression: str) -> bytes:
    """As much of a compressed chunk as ``data`` (possibly cut short) holds.

    Args:
        data: The compressed bytes, complete or cut anywhere.
        compression: The container's name of the codec.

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
    raise _unknown(compression)
