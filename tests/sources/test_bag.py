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
