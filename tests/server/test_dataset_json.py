"""The trajectory JSON the console's API returns."""

from __future__ import annotations

from smi_console.data import TrajectoryMeta
from smi_console.data.records import TrajectoryRecord
from smi_console.server.dataset import record_json


def test_record_json_carries_action_step_beside_onset_step():
    meta = TrajectoryMeta(label="push", side="right", onset_step=12, action_step=30)
    out = record_json(TrajectoryRecord(id=4, meta=meta, steps=375))
    assert (out["onset_step"], out["action_step"]) == (12, 30)
    keys = list(out)
    assert keys.index("action_step") == keys.index("onset_step") + 1
    unknown = record_json(TrajectoryRecord(id=5, meta=TrajectoryMeta(label="push", side="left")))
    assert unknown["action_step"] is None
