"""The skin wire protocol: one patch frame per UDP datagram (docs/skin-protocol.md).

Little-endian, a 24-byte header, then the 301 values::

    offset size field
    0      4    magic      b"SMIS"
    4      1    version    1
    5      1    patch      0 = left, 1 = right
    6      1    encoding   0 = float32 in [0, 1]; 1 = uint16 raw ADC counts
    7      1    flags      bit 0: the patch's self-check passed (valid); others 0
    8      4    seq        uint32 per patch, +1 per frame (wraps)
    12     8    stamp_ns   uint64 sensor timestamp (ns, the driver's clock)
    20     2    count      uint16 number of values (301)
    22     2    reserved   0
    24     ...  values     301 × float32 (1204 bytes) or 301 × uint16 (602 bytes)

Raw counts are normalised per channel by the channel's ADC full scale
(``counts / (2**bits - 1)``, bits from :class:`~smi_console.skin.firmware.FirmwareConfig`:
12 for force and acceleration, 16 for proximity), which is the firmware's own
normalisation before its low-pass filter.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Literal

import numpy as np

from smi_console.errors import InvalidFrameError
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import FRAME_WIDTH, N_CELLS, SIDES, Side

MAGIC = b"SMIS"
VERSION = 1
HEADER = struct.Struct("<4sBBBBIQHH")
HEADER_SIZE = HEADER.size  # 24
Encoding = Literal["float32", "counts"]
ENCODINGS: tuple[Encoding, ...] = ("float32", "counts")
_DTYPES = {"float32": np.dtype("<f4"), "counts": np.dtype("<u2")}
FLAG_VALID = 0x01
MAX_DATAGRAM = HEADER_SIZE + FRAME_WIDTH * 4  # 1228 bytes: fits one Ethernet frame


def _full_scale(config: FirmwareConfig | None = None) -> np.ndarray:
    """``(301,)`` ADC full scale of each column (force f1-f3, proximity, accel ax-az)."""
    cfg = config or FirmwareConfig()
    bits = [cfg.force_bits] * 3 + [cfg.prox_bits] + [cfg.accel_bits] * 3
    return np.tile((2.0 ** np.asarray(bits)) - 1.0, N_CELLS).astype(np.float32)


FULL_SCALE = _full_scale()


@dataclass(frozen=True)
class PatchFrame:
    """One decoded datagram: one patch's frame.

    Attributes:
        side: the patch.
        seq: its sequence number.
        stamp_ns: the sensor timestamp (ns).
        valid: the patch's self-check flag.
        values: ``(301,)`` float32 in [0, 1].
    """

    side: Side
    seq: int
    stamp_ns: int
    valid: bool
    values: np.ndarray


def encode(
    side: Side,
    seq: int,
    stamp_ns: int,
    values: np.ndarray,
    *,
    encoding: Encoding = "float32",
    valid: bool = True,
) -> bytes:
    """One datagram carrying ``values`` (``(301,)`` in [0, 1]) of ``side``'s patch."""
    v = np.asarray(values, np.float32).reshape(-1)
    if v.shape != (FRAME_WIDTH,):
        raise InvalidFrameError(f"a patch frame has {FRAME_WIDTH} values, got {v.shape}")
    if encoding == "counts":
        payload = np.rint(np.clip(v, 0.0, 1.0) * FULL_SCALE).astype("<u2").tobytes()
    else:
        payload = v.astype("<f4").tobytes()
    header = HEADER.pack(
        MAGIC,
        VERSION,
        SIDES.index(side),
        ENCODINGS.index(encoding),
        FLAG_VALID if valid else 0,
        seq & 0xFFFFFFFF,
        stamp_ns & 0xFFFFFFFFFFFFFFFF,
        FRAME_WIDTH,
        0,
    )
    return header + payload


def decode(datagram: bytes) -> PatchFrame:
    """The patch frame in ``datagram``.

    Raises:
        InvalidFrameError: with a one-line reason (too short, bad magic, unknown version,
            patch or encoding, wrong count or size, values not finite or outside [0, 1]).
    """
    if len(datagram) < HEADER_SIZE:
        raise InvalidFrameError(f"datagram of {len(datagram)} bytes is shorter than the header")
    magic, version, patch, enc, flags, seq, stamp, count, _ = HEADER.unpack_from(datagram)
    if magic != MAGIC:
        raise InvalidFrameError(f"bad magic {magic!r} (expected {MAGIC!r})")
    if version != VERSION:
        raise InvalidFrameError(f"protocol version {version} (this console reads {VERSION})")
    if patch >= len(SIDES):
        raise InvalidFrameError(f"patch id {patch} (0 = left, 1 = right)")
    if enc >= len(ENCODINGS):
        raise InvalidFrameError(f"encoding {enc} (0 = float32, 1 = uint16 counts)")
    if count != FRAME_WIDTH:
        raise InvalidFrameError(f"{count} values (a patch frame has {FRAME_WIDTH})")
    encoding = ENCODINGS[enc]
    dtype = _DTYPES[encoding]
    size = HEADER_SIZE + count * dtype.itemsize
    if len(datagram) != size:
        raise InvalidFrameError(f"datagram of {len(datagram)} bytes, expected {size}")
    raw = np.frombuffer(datagram, dtype, count, HEADER_SIZE)
    if encoding == "counts":
        values = raw.astype(np.float32) / FULL_SCALE
        if float(values.max()) > 1.0:
            raise InvalidFrameError("counts beyond the channel's ADC full scale")
    else:
        values = raw.astype(np.float32)
        if not np.all(np.isfinite(values)):
            raise InvalidFrameError("values are NaN or inf")
        if float(values.min()) < 0.0 or float(values.max()) > 1.0:
            raise InvalidFrameError("values outside [0, 1]")
    return PatchFrame(SIDES[patch], int(seq), int(stamp), bool(flags & FLAG_VALID), values)
