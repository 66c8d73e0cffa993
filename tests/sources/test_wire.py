import numpy as np
import pytest

from smi_console.errors import InvalidFrameError
from smi_console.sources import wire


def _values(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random(301).astype(np.float32)


def test_a_float_frame_round_trips_exactly() -> None:
    v = _values()
    data = wire.encode("left", 7, 123_456_789, v)
    assert len(data) == wire.MAX_DATAGRAM == 24 + 301 * 4
    pf = wire.decode(data)
    assert (pf.side, pf.seq, pf.stamp_ns, pf.valid) == ("left", 7, 123_456_789, True)
    assert pf.values.tobytes() == v.tobytes()


def test_raw_counts_are_normalised_by_each_channel_s_full_scale() -> None:
    v = _values(1)
    pf = wire.decode(wire.encode("right", 1, 0, v, encoding="counts", valid=False))
    assert pf.side == "right" and pf.valid is False
    # force/accel: 12-bit counts (step 1/4095), proximity: 16-bit (step 1/65535)
    err = np.abs(pf.values - v).reshape(43, 7)
    assert err[:, [0, 1, 2, 4, 5, 6]].max() <= 0.5 / 4095 + 1e-7
    assert err[:, 3].max() <= 0.5 / 65535 + 1e-7


def test_the_sequence_number_wraps() -> None:
    assert wire.decode(wire.encode("left", 2**32 + 5, 0, _values())).seq == 5


@pytest.mark.parametrize(
    ("mutate", "reason"),
    [
        (lambda d: d[:10], "shorter than the header"),
        (lambda d: b"XXXX" + d[4:], "bad magic"),
        (lambda d: d[:4] + b"\x09" + d[5:], "protocol version 9"),
        (lambda d: d[:5] + b"\x02" + d[6:], "patch id 2"),
        (lambda d: d[:6] + b"\x05" + d[7:], "encoding 5"),
        (lambda d: d[:-4], "expected 1228"),
        (lambda d: d[:20] + (300).to_bytes(2, "little") + d[22:], "300 values"),
        (lambda d: d[:24] + np.float32(np.nan).tobytes() + d[28:], "NaN"),
        (lambda d: d[:24] + np.float32(1.5).tobytes() + d[28:], "outside [0, 1]"),
    ],
)
def test_a_malformed_datagram_gets_a_one_line_reason(mutate, reason: str) -> None:
    data = wire.encode("left", 1, 0, _values())
    with pytest.raises(InvalidFrameError, match=reason.replace("[", r"\[").replace("]", r"\]")):
        wire.decode(mutate(data))


def test_a_frame_of_the_wrong_width_is_refused_at_the_sender() -> None:
    with pytest.raises(InvalidFrameError, match="301 values"):
        wire.encode("left", 0, 0, np.zeros(300))
