from __future__ import annotations

import numpy as np
import pytest

from smi_console.data.codec import decode, encode, signal_hash
from smi_console.errors import CorruptFileError, UnknownNameError

RNG = np.random.default_rng(0)
ARRAYS = {
    "random": RNG.random((375, 301), dtype=np.float32),
    "zeros": np.zeros((375, 301), np.float32),
    "ones": np.ones((375, 301), np.float32),
    "ramp": np.linspace(0, 1, 375 * 301, dtype=np.float32).reshape(375, 301),
    "tiny": np.array([[0.0, 1e-45, 0.5, 1.0]], np.float32),  # a subnormal too
    "one-step": RNG.random((1, 301), dtype=np.float32),
}


@pytest.mark.parametrize("codec", ["shuffle-zlib", "raw"])
@pytest.mark.parametrize("name", list(ARRAYS))
def test_decode_gives_back_the_exact_bytes(name, codec):
    x = ARRAYS[name]
    y = decode(encode(x, codec), codec, x.shape)
    assert y.dtype == np.float32 and y.tobytes() == x.tobytes() and y.flags.writeable


def test_shuffle_zlib_stores_random_planes_and_deflates_structured_ones():
    raw = ARRAYS["ramp"].nbytes
    assert len(encode(ARRAYS["zeros"])) < raw / 100
    assert len(encode(ARRAYS["ramp"])) < raw / 5
    assert len(encode(ARRAYS["random"])) < raw  # the exponent plane still compresses


@pytest.mark.parametrize(
    "damage",
    [
        lambda b: b[: len(b) // 2],
        lambda b: b + b"\x00",
        lambda b: b[:10],
        lambda b: b[:-1],
        lambda b: bytes([9]) + b[1:],  # unknown plane method
    ],
    ids=["half", "extra-byte", "header-only", "one-short", "bad-method"],
)
def test_damaged_blobs_raise_corrupt_file_error(damage):
    blob = encode(ARRAYS["ramp"])
    with pytest.raises(CorruptFileError):
        decode(damage(blob), "shuffle-zlib", (375, 301))
    with pytest.raises(CorruptFileError):
        decode(encode(ARRAYS["ramp"], "raw")[:-4], "raw", (375, 301))


def test_unknown_codec_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match="shuffle-zlib, raw"):
        encode(ARRAYS["zeros"], "lz4")  # type: ignore[arg-type]
    with pytest.raises(UnknownNameError, match="shuffle-zlib, raw"):
        decode(b"", "lz4", (1, 1))


def test_signal_hash_sees_shape_and_every_bit():
    x = ARRAYS["ramp"]
    y = x.copy()
    y.view(np.uint32)[7, 7] ^= 1
    assert signal_hash(x) != signal_hash(y)
    assert signal_hash(x) != signal_hash(x.reshape(301, 375))
    assert signal_hash(x) == signal_hash(x.astype(np.float64))
