"""Loss-free encoding of one trajectory's signals into bytes, and back.

Signals are stored as little-endian float32. The ``shuffle-zlib`` codec splits the four
bytes of every float into four byte planes and deflates each plane that compresses: the
sign/exponent and high mantissa planes of values in [0, 1] compress well, the low
mantissa planes of noisy signals are nearly random and are stored as they are (deflating
them would cost time for nothing). ``raw`` stores the float bytes unchanged. Either way
decoding gives back the exact bytes, checked against a SHA-256 of the float32 stream.

``shuffle-zlib`` blob layout: four 5-byte plane headers (``uint8`` method, 0 = stored,
1 = zlib; ``uint32`` little-endian payload length), then the four payloads in plane
order (plane 0 = least significant byte).
"""

from __future__ import annotations

import hashlib
import struct
import zlib
from typing import Literal

import numpy as np

from smi_console.errors import CorruptFileError, UnknownNameError

Codec = Literal["shuffle-zlib", "raw"]
CODECS: tuple[Codec, ...] = ("shuffle-zlib", "raw")
DTYPE = np.dtype("<f4")
_ZLIB_LEVEL = 1  # level 1 is ~2x faster than 6 and only ~3 % larger on skin frames
_PROBE_SLICES, _PROBE_BYTES = 8, 1024  # evenly spaced samples deflated to judge a plane
_WORTH_IT = 0.9  # deflate a plane only if the probe shrinks below this fraction
_HEADER = struct.Struct("<BI")
_STORED, _ZLIB = 0, 1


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
    if codec != "shuffle-zlib":
        raise UnknownNameError("signal codec", codec, CODECS)
    planes = np.ascontiguousarray(arr.view(np.uint8).reshape(-1, DTYPE.itemsize).T)
    headers, payloads = [], []
    for plane in planes:
        data = plane.tobytes()
        probe = _probe(data)
        method = _STORED
        if len(zlib.compress(probe, _ZLIB_LEVEL)) < _WORTH_IT * len(probe):
            packed = zlib.compress(data, _ZLIB_LEVEL)
            if len(packed) < len(data):
                data, method = packed, _ZLIB
        headers.append(_HEADER.pack(method, len(data)))
        payloads.append(data)
    return b"".join(headers + payloads)


def _probe(data: bytes) -> bytes:
    """Evenly spaced slices of a plane: a cheap sample of how well all of it deflates."""
    if len(data) <= _PROBE_SLICES * _PROBE_BYTES:
        return data
    step = (len(data) - _PROBE_BYTES) // (_PROBE_SLICES - 1)
    return b"".join(data[i * step : i * step + _PROBE_BYTES] for i in range(_PROBE_SLICES))


def decode(blob: bytes, codec: str, shape: tuple[int, int], *, what: str = "signals") -> np.ndarray:
    """Decode ``blob`` back into a ``shape`` float32 array.

    Raises:
        CorruptFileError: the blob does not decode, or decodes to the wrong size.
        UnknownNameError: ``codec`` is not one of :data:`CODECS`.
    """
    n = int(np.prod(shape))
    if codec == "raw":
        if len(blob) != n * DTYPE.itemsize:
            raise CorruptFileError(f"{what}: {len(blob)} bytes, expected {n * DTYPE.itemsize}")
        return np.frombuffer(blob, DTYPE).reshape(shape).astype(np.float32)
    if codec != "shuffle-zlib":
        raise UnknownNameError("signal codec", codec, CODECS)
    out = np.empty((n, DTYPE.itemsize), np.uint8)
    view = memoryview(blob)
    offset = DTYPE.itemsize * _HEADER.size
    if len(view) < offset:
        raise CorruptFileError(f"{what}: signal blob is truncated ({len(view)} bytes)")
    for k in range(DTYPE.itemsize):
        method, length = _HEADER.unpack_from(view, k * _HEADER.size)
        payload = view[offset : offset + length]
        offset += length
        try:
            data = zlib.decompress(payload) if method == _ZLIB else payload
        except zlib.error as exc:
            raise CorruptFileError(f"{what}: compressed signals do not decode ({exc})") from None
        if method not in (_STORED, _ZLIB) or len(data) != n or len(payload) != length:
            raise CorruptFileError(f"{what}: byte plane {k} is damaged (method {method})")
        out[:, k] = np.frombuffer(data, np.uint8)
    if offset != len(view):
        raise CorruptFileError(f"{what}: {len(view) - offset} unexpected bytes after the signals")
    return out.view(DTYPE).reshape(shape).astype(np.float32, copy=False)
