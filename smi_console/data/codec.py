"""Loss-free encoding of one trajectory's signals into bytes, and back.

Signals are stored as little-endian float32. The ``shuffle-zlib`` codec groups the four
bytes of every float into four planes before deflating them (sign/exponent bytes of
values in [0, 1] are nearly constant, so the planes compress better than the raw
stream); ``raw`` stores the bytes as they are. Either way decoding gives back the exact
bytes, checked against a SHA-256 of the raw float32 stream.
"""

from __future__ import annotations

import hashlib
import zlib
from typing import Literal

import numpy as np

from smi_console.errors import CorruptFileError, UnknownNameError

Codec = Literal["shuffle-zlib", "raw"]
CODECS: tuple[Codec, ...] = ("shuffle-zlib", "raw")
DTYPE = np.dtype("<f4")
_ZLIB_LEVEL = 1  # level 1 is ~2x faster than 6 and only ~3 % larger on skin frames


def signal_hash(signals: np.ndarray) -> str:
    """SHA-256 (hex) of the little-endian float32 bytes of ``signals``, shape included."""
    arr = np.ascontiguousarray(signals, dtype=DTYPE)
    h = hashlib.sha256(f"{arr.shape}".encode())
    h.update(arr.data)
    return h.hexdigest()


def encode(signals: np.ndarray, codec: Codec = "shuffle-zlib") -> bytes:
    """Encode a ``(T, W)`` float32 array to bytes with ``codec``."""
    arr = np.ascontiguousarray(signals, dtype=DTYPE)
    if codec == "raw":
        return arr.tobytes()
    if codec == "shuffle-zlib":
        planes = arr.view(np.uint8).reshape(-1, DTYPE.itemsize).T
        return zlib.compress(np.ascontiguousarray(planes).data, _ZLIB_LEVEL)
    raise UnknownNameError("signal codec", codec, CODECS)


def decode(blob: bytes, codec: str, shape: tuple[int, int], *, what: str = "signals") -> np.ndarray:
    """Decode ``blob`` back into a ``shape`` float32 array.

    Raises:
        CorruptFileError: the blob does not decode, or decodes to the wrong size.
        UnknownNameError: ``codec`` is not one of :data:`CODECS`.
    """
    n = int(np.prod(shape)) * DTYPE.itemsize
    if codec == "raw":
        data = bytes(blob)
    elif codec == "shuffle-zlib":
        try:
            data = zlib.decompress(blob)
        except zlib.error as exc:
            raise CorruptFileError(f"{what}: compressed signals do not decode ({exc})") from None
    else:
        raise UnknownNameError("signal codec", codec, CODECS)
    if len(data) != n:
        raise CorruptFileError(f"{what}: decoded {len(data)} bytes, expected {n} for shape {shape}")
    if codec == "shuffle-zlib":
        planes = np.frombuffer(data, np.uint8).reshape(DTYPE.itemsize, -1)
        out = np.ascontiguousarray(planes.T).view(DTYPE)
    else:
        out = np.frombuffer(data, DTYPE).copy()
    return out.reshape(shape).astype(np.float32, copy=False)
