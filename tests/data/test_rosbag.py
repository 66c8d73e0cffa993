from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg

from smi_console.classes import CLASS_SLUGS
from smi_console.data import Store, TrajectoryMeta
from smi_console.data.bag_foxglove import COMMAND_FIELDS, LoopTick, write_mcap_foxglove
from smi_console.data.bag_import import import_bag
from smi_console.data.bag_layout import (
    END,
    LABEL_TOPIC,
    SKIN_FRAME_MSG,
    SKIN_FRAME_TYPE,
    SKIN_LABEL_MSG,
    SKIN_LABEL_TYPE,
    SKIN_TOPICS,
    START,
    TICK_NS,
    skin_typestore,
)
from smi_console.data.bag_read import BagReader, read_bag
from smi_console.data.bag_write import write_bag
from smi_console.errors import (
    CorruptFileError,
    InvalidFrameError,
    ShapeError,
    StateConflictError,
    UnknownNameError,
)
from tests.data.conftest import snapshot
from tests.data.workers import synthetic

REPO = Path(__file__).resolve().parents[2]
STORAGES = ("sqlite3", "mcap")
SUFFIX = {"sqlite3": ".db3", "mcap": ".mcap"}


@pytest.fixture
def small(tmp_path):
    """Five trajectories on both patches, one tagged and one soft-deleted."""
    with Store.create(tmp_path / "small") as s:
        s.append_many([synthetic(seed) for seed in range(5)])
        s.tag(3, "reviewed")
        s.delete(2)
        yield s


@pytest.fixture(params=STORAGES)
def bag(request, small, tmp_path):
    summary = write_bag(small, tmp_path / "bag", storage=request.param)
    assert (summary.n_trajectories, summary.n_frames) == (4, 4 * 375)
    return summary.path


def tree_digest(path: Path) -> dict[str, str]:
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {
        str(p.relative_to(path.parent)): hashlib.sha256(p.read_bytes()).hexdigest() for p in files
    }


def bag_file(bag: Path) -> Path:
    (f,) = [p for p in bag.iterdir() if p.suffix in (".db3", ".mcap")]
    return f


def test_store_to_bag_to_store_gives_the_same_bytes_and_metadata(small, bag, tmp_path):
    result = import_bag(bag, tmp_path / "copy")
    assert result.created and result.skipped == 0 and result.ids == [1, 3, 4, 5]
    with Store.open(tmp_path / "copy") as copy:
        assert copy.records() == small.records()  # ids, meta, steps, signal_sha256
        for r in small.records():
            assert copy.get(r.id).signals.tobytes() == small.get(r.id).signals.tobytes()
        assert copy.data_hash() == small.data_hash() and copy.steps == 375
        assert copy.record(3).meta.tags == ("reviewed",) and copy.check().ok


def test_the_bag_is_a_plain_rosbag2_bag_that_rosbags_reads_on_its_own(small, bag):
    typestore = skin_typestore()
    with Reader(bag) as reader:
        topics = {t: (i.msgtype, i.msgcount) for t, i in reader.topics.items()}
        assert topics == {
            "/smi/skin/left": (SKIN_FRAME_TYPE, 3 * 375),  # ids 1, 3, 5 (2 is deleted)
            "/smi/skin/right": (SKIN_FRAME_TYPE, 375),  # id 4
            LABEL_TOPIC: (SKIN_LABEL_TYPE, 2 * 4),
        }
        conn = next(c for c in reader.connections if c.topic == "/smi/skin/left")
        msgs = [
            typestore.deserialize_cdr(raw, SKIN_FRAME_TYPE) for _, _, raw in reader.messages([conn])
        ]
    first = small.get(1)
    assert np.array_equal(np.stack([m.values for m in msgs[:375]]), first.signals)
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs[:375]])
    assert np.all(np.diff(stamps) == TICK_NS) and stamps[0] == int(first.record.meta.created * 1e9)
    assert [m.seq for m in msgs[:3]] == [0, 1, 2] and msgs[750].seq == 375 * 3  # after id 4 (right)
    assert all(m.valid and m.patch == "left" and m.header.frame_id == "left_patch" for m in msgs)


def test_read_bag_gives_per_patch_arrays_and_the_labelled_spans(small, bag):
    contents = read_bag(bag)
    left, right = contents.patches["left"], contents.patches["right"]
    assert left.values.shape == (1125, 301) and right.values.shape == (375, 301)
    assert left.values.dtype == np.float32 and left.valid.all() and left.seq.dtype == np.int64
    assert [(s.label, s.side, s.tid, s.steps) for s in contents.spans] == [
        (r.label, r.side, r.id, 375) for r in small.records()
    ]
    span = contents.spans[1]
    assert span.end_ns - span.start_ns == 374 * TICK_NS and span.meta == small.record(3).meta
    assert np.array_equal(contents.frames(span).values, small.get(3).signals)


def test_ticks_come_one_at_a_time_in_time_order(bag):
    with BagReader(bag, label_topic=None) as reader:
        assert reader.frame_counts == {"left": 1125, "right": 375}
        assert reader.sides == ("left", "right")
        ticks = list(reader.ticks())
        assert reader.start_ns == ticks[0].stamp_ns
        late = list(reader.ticks(start_ns=ticks[-10].stamp_ns))
    assert len(ticks) == 1500 and [t.seq for t in ticks] == list(range(1500))
    assert [t.side for t in ticks[749:751]] == ["left", "right"] and len(late) == 10
    assert ticks[0].values.shape == (301,) and ticks[0].valid and isinstance(ticks[0].stamp_ns, int)


def test_importing_a_bag_twice_adds_nothing_the_second_time(bag, tmp_path, caplog):
    import_bag(bag, tmp_path / "copy")
    with Store.open(tmp_path / "copy") as copy:
        before = snapshot(copy)
    with caplog.at_level("WARNING"):
        again = import_bag(bag, tmp_path / "copy")
    assert again.ids == [] and again.skipped == 4 and not again.created
    with Store.open(tmp_path / "copy") as copy:
        assert snapshot(copy) == before
    assert "already in the store" in caplog.text


def test_importing_into_a_store_with_data_gives_new_ids_and_keeps_the_bag(small, bag, tmp_path):
    digest = tree_digest(bag)
    with Store.create(tmp_path / "other") as other:
        other.append(*synthetic(99))
    result = import_bag(bag, tmp_path / "other", mark_imported=True)
    assert result.ids == [2, 3, 4, 5] and tree_digest(bag) == digest
    with Store.open(tmp_path / "other") as other:
        assert other.get(3).signals.tobytes() == small.get(3).signals.tobytes()
        assert other.counts("source") == {"sim": 1, "recorded": 0, "imported": 4}


def test_writing_refuses_an_existing_path_and_leaves_it_as_it_was(small, bag):
    digest = tree_digest(bag)
    with pytest.raises(StateConflictError, match="exists"):
        write_bag(small, bag, storage="mcap")
    assert tree_digest(bag) == digest


def test_a_failed_write_leaves_nothing_behind(tmp_path):
    bad = synthetic(1)[0].copy()
    bad[10, 5] = np.nan
    items = [synthetic(0), (bad, synthetic(1)[1])]
    with pytest.raises(InvalidFrameError, match="NaN"):
        write_bag(items, tmp_path / "bag")
    assert list(tmp_path.iterdir()) == []


def _damage(kind: str):
    def make(bag: Path) -> None:
        f = bag_file(bag)
        data = f.read_bytes()
        if kind == "truncated":
            f.write_bytes(data[: len(data) // 2])
        elif kind == "garbage":
            f.write_bytes(np.random.default_rng(0).bytes(5000))
        elif kind == "no-metadata":
            (bag / "metadata.yaml").unlink()
        elif kind == "empty":
            f.write_bytes(b"")

    return make


@pytest.mark.parametrize("kind", ["truncated", "garbage", "no-metadata", "empty"])
def test_a_damaged_bag_is_one_clear_error_and_creates_no_store(bag, tmp_path, kind):
    _damage(kind)(bag)
    with pytest.raises(CorruptFileError, match="not a readable rosbag2 bag"):
        import_bag(bag, tmp_path / "new")
    assert not (tmp_path / "new").exists()
    with pytest.raises(CorruptFileError):
        read_bag(bag)


def test_a_bag_that_is_not_there_or_not_a_bag_says_so(tmp_path):
    with pytest.raises(Exception, match="no bag at"):
        read_bag(tmp_path / "nope")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(CorruptFileError, match="not a readable"):
        read_bag(tmp_path / "notes.txt")


def test_a_missing_topic_is_named_with_the_topics_the_bag_has(bag, tmp_path):
    with pytest.raises(UnknownNameError, match=r"'/robot/skin'; valid: /smi/label, /smi/skin/left"):
        read_bag(bag, skin_topics={"left": "/robot/skin"})
    with pytest.raises(UnknownNameError, match="'/labels'"):
        import_bag(bag, tmp_path / "new", label_topic="/labels")
    assert not (tmp_path / "new").exists()


# ---------------------------------------------------------------- bags written by hand
def _raw_bag(path: Path, frames, labels=(), *, frame_msg: str = SKIN_FRAME_MSG) -> Path:
    """A bag of ``frames`` ``(side, seq, valid, values)`` at 10 ms ticks and ``labels``
    ``(event, side, tick, label, meta_json)``, written with rosbags alone."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(frame_msg, SKIN_FRAME_TYPE))
    ts.register(get_types_from_msg(SKIN_LABEL_MSG, SKIN_LABEL_TYPE))
    T, H = ts.types["builtin_interfaces/msg/Time"], ts.types["std_msgs/msg/Header"]
    F, L = ts.types[SKIN_FRAME_TYPE], ts.types[SKIN_LABEL_TYPE]

    def header(tick: int) -> object:
        ns = 10**12 + tick * TICK_NS
        return H(stamp=T(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")

    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {
            s: w.add_connection(t, SKIN_FRAME_TYPE, typestore=ts) for s, t in SKIN_TOPICS.items()
        }
        lab = w.add_connection(LABEL_TOPIC, SKIN_LABEL_TYPE, typestore=ts)
        for event, side, tick, label, meta in labels:
            msg = L(header=header(tick), event=event, patch=side, label=label, steps=0,
                    signal_sha256="", meta_json=meta)  # fmt: skip
            w.write(lab, 10**12 + tick * TICK_NS, ts.serialize_cdr(msg, SKIN_LABEL_TYPE))
        for tick, (side, seq, valid, values) in enumerate(frames):
            msg = F(header=header(tick), seq=seq, patch=side, valid=valid, values=values)
            w.write(conns[side], 10**12 + tick * TICK_NS, ts.serialize_cdr(msg, SKIN_FRAME_TYPE))
    return path


def _values(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, 301), dtype=np.float32)


def test_bare_labels_from_another_recorder_import_as_imported(tmp_path):
    v = _values(8)
    frames = [("right", 100 + k, True, v[k]) for k in range(8)]
    labels = [(START, "right", 2, "push", ""), (END, "right", 6, "push", "")]
    bag = _raw_bag(tmp_path / "bag", frames, labels)
    result = import_bag(bag, tmp_path / "store")
    with Store.open(tmp_path / "store") as s:
        t = s.get(result.ids[0])
    assert np.array_equal(t.signals, v[2:7]) and s.steps is None  # the labels give no length
    assert (t.record.label, t.record.side, t.record.meta.source) == ("push", "right", "imported")
    assert t.record.meta.created == pytest.approx(1000.02)


def test_frames_of_another_length_are_refused(tmp_path):
    other = SKIN_FRAME_MSG.replace("float32[301] values", "float32[] values")
    bag = _raw_bag(tmp_path / "bag", [("left", 0, True, _values(1)[0, :300])], frame_msg=other)
    with pytest.raises(ShapeError, match="300 elements, a skin frame has 301"):
        read_bag(bag, label_topic=None)


def test_nan_in_a_frame_is_refused(tmp_path):
    v = _values(3)
    v[1, 17] = np.nan
    bag = _raw_bag(tmp_path / "bag", [("left", k, True, v[k]) for k in range(3)])
    with pytest.raises(InvalidFrameError, match="1 are NaN/inf"):
        read_bag(bag, label_topic=None)


@pytest.mark.parametrize(
    ("frames", "labels", "error", "match"),
    [
        ([("left", k, k != 2, None) for k in range(4)], [(START, "left", 0, "pull", ""), (END, "left", 3, "pull", "")], InvalidFrameError, "flagged invalid"),
        ([("left", k + (k > 1), True, None) for k in range(4)], [(START, "left", 0, "pull", ""), (END, "left", 3, "pull", "")], CorruptFileError, "seq jumps from 1 to 3"),
        ([("left", k, True, None) for k in range(4)], [(END, "left", 3, "pull", "")], CorruptFileError, "an END on left without a START"),
        ([("left", k, True, None) for k in range(4)], [(START, "left", 0, "pull", ""), (END, "left", 3, "push", "")], CorruptFileError, "END says 'push'"),
        ([("left", k, True, None) for k in range(4)], [(START, "left", 0, "wave", ""), (END, "left", 3, "wave", "")], CorruptFileError, "unknown class 'wave'"),
        ([("left", k, True, None) for k in range(4)], [(START, "left", 0, "pull", "{"), (END, "left", 3, "pull", "")], CorruptFileError, "meta_json is not valid"),
        ([("left", k, True, None) for k in range(4)], [(START, "top", 0, "pull", ""), (END, "top", 3, "pull", "")], CorruptFileError, "patch 'top'"),
        ([("left", k, True, None) for k in range(4)], [], Exception, "no labelled span"),
    ],
    ids=["invalid-frames", "gap", "end-alone", "labels-differ", "unknown-class", "bad-json", "bad-patch", "no-labels"],
)  # fmt: skip
def test_a_bad_span_is_one_clear_error_and_changes_nothing(tmp_path, frames, labels, error, match):
    v = _values(len(frames))
    frames = [(s, q, ok, v[k]) for k, (s, q, ok, _) in enumerate(frames)]
    bag = _raw_bag(tmp_path / "bag", frames, labels)
    with Store.create(tmp_path / "store") as s:
        s.append(*synthetic(0))
        before = snapshot(s)
    with pytest.raises(error, match=match):
        import_bag(bag, tmp_path / "store")
    with Store.open(tmp_path / "store") as s:
        assert snapshot(s) == before


def test_a_span_the_bag_ends_inside_is_skipped(tmp_path, caplog):
    v = _values(4)
    labels = [
        (START, "left", 0, "pull", ""),
        (END, "left", 1, "pull", ""),
        (START, "left", 2, "push", ""),
    ]
    bag = _raw_bag(tmp_path / "bag", [("left", k, True, v[k]) for k in range(4)], labels)
    with caplog.at_level("WARNING"):
        assert len(read_bag(bag).spans) == 1
    assert "has no END" in caplog.text


# -------------------------------------------------------------------------- layout
def test_the_shipped_msg_package_matches_the_registered_definitions():
    pkg = REPO / "ros" / "smi_msgs"
    assert (pkg / "msg" / "SkinFrame.msg").read_text() == SKIN_FRAME_MSG
    assert (pkg / "msg" / "SkinLabel.msg").read_text() == SKIN_LABEL_MSG
    cmake = (pkg / "CMakeLists.txt").read_text()
    assert '"msg/SkinFrame.msg"' in cmake and '"msg/SkinLabel.msg"' in cmake
    assert "<name>smi_msgs</name>" in (pkg / "package.xml").read_text()


# ------------------------------------------------------------------------- foxglove
def _mcap(path: Path) -> tuple[dict, dict[str, list]]:
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {
            c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
            for c in summary.channels.values()
        }  # fmt: skip
        messages: dict[str, list] = {}
        for _, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append(message)
    return channels, messages


def test_the_foxglove_mcap_has_the_expected_channels_schemas_and_counts(small, tmp_path):
    items = list(small.iter_trajectories([1, 4]))  # left, right
    stamps = 10**18 + TICK_NS * np.arange(3)
    probs = np.full((2, len(CLASS_SLUGS)), 1 / len(CLASS_SLUGS))
    probs[1, CLASS_SLUGS.index("push")] = 0.9
    loop = [LoopTick(int(ns), probs, np.arange(16.0).reshape(2, 8)) for ns in stamps]
    summary = write_mcap_foxglove(items, tmp_path / "fx.mcap", loop=loop)
    assert (summary.n_trajectories, summary.n_frames, summary.n_loop_ticks) == (2, 750, 3)
    channels, messages = _mcap(summary.path)
    assert channels == {
        "/smi/skin/left": ("smi.SkinFrame", "jsonschema", "json"),
        "/smi/skin/right": ("smi.SkinFrame", "jsonschema", "json"),
        "/smi/label": ("foxglove.Log", "protobuf", "protobuf"),
        "/smi/label/active": ("smi.ActiveLabel", "jsonschema", "json"),
        "/smi/probabilities/left": ("smi.ClassProbabilities", "jsonschema", "json"),
        "/smi/probabilities/right": ("smi.ClassProbabilities", "jsonschema", "json"),
        "/smi/command/left": ("smi.ArmCommand", "jsonschema", "json"),
        "/smi/command/right": ("smi.ArmCommand", "jsonschema", "json"),
    }
    counts = {t: len(m) for t, m in messages.items()}
    assert counts["/smi/skin/left"] == counts["/smi/skin/right"] == 375
    assert (
        counts["/smi/label"] == counts["/smi/label/active"] == 4
        and counts["/smi/command/left"] == 3
    )
    frame = json.loads(messages["/smi/skin/right"][10].data)
    want = np.round(items[1].signals[10].reshape(43, 7), 5)
    assert np.allclose(frame["az"], want[:, 6], atol=1e-9) and len(frame["f1"]) == 43
    assert frame["seq"] == 385 and frame["valid"] is True
    assert (
        messages["/smi/skin/right"][10].log_time
        == frame["timestamp"]["sec"] * 10**9 + frame["timestamp"]["nsec"]
    )
    p = json.loads(messages["/smi/probabilities/right"][0].data)
    assert p["push"] == 0.9 and p["top"] == "push" and "torque_left" in p
    cmd = json.loads(messages["/smi/command/right"][2].data)
    assert [cmd[k] for k in COMMAND_FIELDS] == list(range(8, 16))
    assert b"start torque-left on the left patch" in messages["/smi/label"][0].data


def test_a_store_gives_a_foxglove_mcap_without_loop_channels(small, tmp_path):
    summary = write_mcap_foxglove(small, tmp_path / "fx.mcap")
    channels, _ = _mcap(summary.path)
    assert set(channels) == {"/smi/skin/left", "/smi/skin/right", "/smi/label", "/smi/label/active"}
    assert summary.n_trajectories == 4 and sorted(p.name for p in tmp_path.iterdir()) == [
        "fx.mcap",
        "small",
    ]


def test_a_loop_tick_of_the_wrong_shape_is_refused_and_leaves_no_file(tmp_path):
    loop = [LoopTick(0, np.zeros((2, 17)), np.zeros((2, 7)))]
    with pytest.raises(ShapeError, match=r"expected \(2, 17\) and \(2, 8\)"):
        write_mcap_foxglove([synthetic(0)], tmp_path / "fx.mcap", loop=loop)
    assert list(tmp_path.iterdir()) == []


def test_placing_bare_pairs_uses_the_first_trajectory_creation_time(tmp_path):
    meta = TrajectoryMeta(label="push", side="left", created=12.3456)
    summary = write_bag([(_values(4), meta)], tmp_path / "bag", storage="sqlite3")
    contents = read_bag(summary.path)
    assert contents.spans[0].start_ns == 12_340_000_000 and contents.spans[0].tid is None
