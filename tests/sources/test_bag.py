"""A ROS 2 bag written by the exporter, played back as a frame source."""

import numpy as np
import pytest

from smi_console.data.bag_write import write_bag
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.store import Store
from smi_console.errors import SourceError
from smi_console.sources.spec import open_source, parse_source


def _store(path):
    rng = np.random.default_rng(0)
    traj = []
    with Store.create(path) as store:
        for side in ("left", "right"):
            x = rng.random((375, 301)).astype(np.float32)
            store.append(x, TrajectoryMeta(label="push", side=side))
            traj.append((side, x))
    return traj


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_bag_plays_its_frames_tick_by_tick_and_loops(tmp_path, storage: str) -> None:
    traj = _store(tmp_path / "s")
    with Store.open(tmp_path / "s", readonly=True) as store:
        bag = write_bag(store, tmp_path / "bag", storage=storage).path
    src = open_source(parse_source(f"bag:{bag}"), loop=True)
    try:
        got = [src.read(0.0) for _ in range(750)]
        # the exporter puts trajectories one after another: left first, then right
        assert all(g.valid == (True, False) for g in got[:375])
        assert all(g.valid == (False, True) for g in got[375:])
        assert np.array_equal(np.stack([g.values[0] for g in got[:375]]), traj[0][1])
        assert np.array_equal(np.stack([g.values[1] for g in got[375:]]), traj[1][1])
        assert np.all(got[-1].values[0] == traj[0][1][-1])  # the silent patch holds its last
        st = src.status()
        assert (st.kind, st.can_inject, st.looping) == ("bag", False, True)
        again = src.read(0.0)  # looped
        assert again.valid == (True, False) and np.array_equal(again.values[0], traj[0][1][0])
    finally:
        src.close()


def test_a_missing_or_broken_bag_is_one_clear_error(tmp_path) -> None:
    with pytest.raises(SourceError, match="cannot play the bag"):
        open_source(parse_source(f"bag:{tmp_path / 'none'}"))
    (tmp_path / "x.mcap").write_bytes(b"garbage")
    with pytest.raises(SourceError, match="cannot play the bag"):
        open_source(parse_source(f"bag:{tmp_path / 'x.mcap'}"))


def _driver_bag(path, n: int, *, offset_ns: int, jitter_ns: int):
    """A bag as a driver's recorder writes it: both patches every 10 ms, header stamps on
    the driver's clock (``offset_ns`` from the receive times) with jitter."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from smi_console.data.bag_layout import SKIN_FRAME_MSG, SKIN_FRAME_TYPE, SKIN_TOPICS

    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(SKIN_FRAME_MSG, SKIN_FRAME_TYPE))
    T, H, F = (ts.types[k] for k in ("builtin_interfaces/msg/Time", "std_msgs/msg/Header",
                                      SKIN_FRAME_TYPE))  # fmt: skip
    rng = np.random.default_rng(0)
    values = rng.random((n, 2, 301), dtype=np.float32)
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {
            s: w.add_connection(t, SKIN_FRAME_TYPE, typestore=ts) for s, t in SKIN_TOPICS.items()
        }
        for k in range(n):
            for j, side in enumerate(("left", "right")):
                recv = 10**15 + k * 10_000_000 + j * 1000
                ns = recv + offset_ns + int(rng.integers(-jitter_ns, jitter_ns + 1))
                msg = F(header=H(stamp=T(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""),
                        seq=k, patch=side, valid=True, values=values[k, j])  # fmt: skip
                w.write(conns[side], recv, ts.serialize_cdr(msg, SKIN_FRAME_TYPE))
    return path, values


def test_a_driver_s_bag_with_its_own_clock_and_jitter_plays_one_frame_a_tick(tmp_path) -> None:
    from smi_console.sources.collect import collect

    bag, values = _driver_bag(tmp_path / "drv", 200, offset_ns=-3_000_000_000, jitter_ns=3_000_000)
    src = open_source(parse_source(f"bag:{bag}"), loop=False)
    try:
        got = [src.read(0.0) for _ in range(200)]
        assert all(g is not None and g.valid == (True, True) for g in got)
        assert np.array_equal(np.stack([g.values for g in got]), values)
        assert src.read(0.0) is None and src.status().ended
    finally:
        src.close()
    assert len(collect(parse_source(f"bag:{bag}"), 5.0).frames) == 200
