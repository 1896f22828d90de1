"""Every chunk and message decompression of the recording formats, written once.

Compression names are the containers' own: ``""``/``"none"``, ``"zstd"``,
``"lz4"`` (the LZ4 frame format) and ``"bz2"``. Each function raises the
codec's own error on damaged data; adapters turn that into damage.
"""

from __future__ import annotations

import bz2
from typing import Any

import lz4.frame
import zstandard

#: The most lira inflates one chunk or message to: a decompression bomb stops here.
MAX_INFLATE = 512 * 1024 * 1024


class InflateError(ValueError):
    """A chunk would inflate to more than its container says, or than lira allows."""


def _unknown(compression: str) -> ValueError:
    return ValueError(f"unknown chunk compression {compression!r}")


def _gib(n: int) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def _cap(size: int | None) -> int:
    if size is not None and size > MAX_INFLATE:
        msg = (
            f"a chunk declares {_gib(size)} uncompressed, more than the {_gib(MAX_INFLATE)} "
            "lira inflates (a decompression bomb, or a damaged header)"
        )
        raise InflateError(msg)
    return MAX_INFLATE if size is None else size


#: Inflated in steps of this many bytes: a codec allocates its whole output limit up front.
_STEP = 8 * 1024 * 1024


def _bounded(data: bytes, compression: str, cap: int) -> bytes:
    """Inflate at most ``cap + 1`` bytes, step by step, so that too much is seen without being made."""
    pieces: list[bytes] = []
    made = 0
    if compression == "zstd":
        with zstandard.ZstdDecompressor().stream_reader(data) as reader:
            while made <= cap and (piece := reader.read(min(_STEP, cap + 1 - made))):
                pieces.append(piece)
                made += len(piece)
    elif compression in ("lz4", "bz2"):
        inflater: Any = (
            lz4.frame.LZ4FrameDecompressor() if compression == "lz4" else bz2.BZ2Decompressor()
        )
        pieces.append(inflater.decompress(data, max_length=min(_STEP, cap + 1)))
        made = len(pieces[0])
        while made <= cap and not inflater.eof and not inflater.needs_input:
            pieces.append(inflater.decompress(b"", max_length=min(_STEP, cap + 1 - made)))
            made += len(pieces[-1])
    else:
        raise _unknown(compression)
    # A chunk inflates in one piece: returned as it is, not copied again.
    if len(pieces) == 1:
        return pieces[0]
    return b"".join(pieces)


def decompress(data: bytes, compression: str, size: int | None = None) -> bytes:
    """A whole compressed chunk or message, never inflated past its size or :data:`MAX_INFLATE`.

    Args:
        data: The compressed bytes.
        compression: The container's name of the codec.
        size: The uncompressed size when the container records it.

    Raises:
        InflateError: The size is over the limit, or the data inflates to more.
        ValueError: Unknown compression (the codecs raise their own errors on damage).
    """
    if compression in ("", "none"):
        return data
    cap = _cap(size)
    out = _bounded(data, compression, cap)
    if len(out) > cap:
        said = (
            f"more than the {size} bytes it declares"
            if size is not None
            else f"more than {_gib(cap)}"
        )
        msg = f"a chunk inflates to {said} (a decompression bomb, or damage)"
        raise InflateError(msg)
    return out


def decompress_prefix(data: bytes, compression: str) -> bytes:
    """As much of a compressed chunk as ``data`` (possibly cut short) holds, up to :data:`MAX_INFLATE`.

    Args:
        data: The compressed bytes, complete or cut anywhere.
        compression: The container's name of the codec.

    Raises:
        ValueError: Unknown compression.
    """
    if compression in ("", "none"):
        return data
    if compression == "zstd":
        # Fed a little at a time, so that a bomb is stopped at the limit, not after it.
        inflater = zstandard.ZstdDecompressor().decompressobj()
        out = bytearray()
        for start in range(0, len(data), 1024):
            out += inflater.decompress(data[start : start + 1024])
            if len(out) > MAX_INFLATE:
                break
        return bytes(out[:MAX_INFLATE])
    if compression not in ("lz4", "bz2"):
        raise _unknown(compression)
    # Fed a piece at a time: what inflated before a damaged byte is kept.
    piecewise: Any = (
        lz4.frame.LZ4FrameDecompressor() if compression == "lz4" else bz2.BZ2Decompressor()
    )
    out = bytearray()
    try:
        for start in range(0, len(data), _PIECE):
            out += piecewise.decompress(
                data[start : start + _PIECE], max_length=MAX_INFLATE + 1 - len(out)
            )
            if len(out) > MAX_INFLATE or piecewise.eof:
                break
    except Exception:  # noqa: BLE001 - lz4 and bz2 raise their own on damage; keep what came before
        pass
    return bytes(out[:MAX_INFLATE])


#: Compressed bytes fed at once to an inflater that must keep what came before damage.
_PIECE = 64 * 1024
