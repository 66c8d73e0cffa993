"""``smi-console skin health`` on a replay with injected faults, and on a live UDP stream."""

import json
import threading

import numpy as np
import pytest

from smi_console.cli import main
from smi_console.sources.collect import collect
from smi_console.sources.spec import SourceSpec


@pytest.fixture(scope="module")
def rest_frames() -> np.ndarray:
    """12 s of both simulated patches at rest (firmware noise on)."""
    return collect(SourceSpec("sim"), 12.0).frames


def _cells(out: dict, side: str) -> dict[int, dict]:
    return {c["cell"]: c for c in out["patches"][side]["cells"] if c["verdict"] != "ok"}


def test_dead_and_stuck_cells_injected_into_a_replay_are_found(tmp_path, rest_frames, capsys):
    clean = tmp_path / "clean.npy"
    np.save(clean, rest_frames)
    assert main(["skin", "health", f"replay:{clean}", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "ok" and not _cells(out, "left") and not _cells(out, "right")

    bad = rest_frames.copy()
    bad[:, 0, 5 * 7 + 1] = 0.0  # left cell 5, f2: dead
    bad[:, 1, 12 * 7 + 3] = 0.37  # right cell 12, proximity: stuck
    bad[:, 0, 20 * 7 + 4] = np.median(bad[:, 0, 20 * 7 + 4])  # left cell 20, ax: stuck
    faulty = tmp_path / "faulty.npy"
    np.save(faulty, bad)
    before = faulty.read_bytes()
    assert main(["skin", "health", f"replay:{faulty}", "--json"]) == 1  # a bad cell: exit 1
    out = json.loads(capsys.readouterr().out)
    left, right = _cells(out, "left"), _cells(out, "right")
    assert set(left) == {5, 20} and set(right) == {12}
    assert left[5]["channels"]["f2"]["dead"] and left[20]["channels"]["ax"]["stuck"]
    assert right[12]["channels"]["p"]["stuck"]
    assert all(v["verdict"] == "bad" for v in [*left.values(), *right.values()])
    assert faulty.read_bytes() == before  # a read never writes

    assert main(["skin", "health", f"replay:{faulty}"]) == 1  # the text form says so
    text = capsys.readouterr().out
    assert "left c05 bad" in text and "right c12 bad" in text


def test_a_udp_stream_s_health_counts_its_losses(rest_frames, capsys):
    import socket

    from smi_console.sources.sender import SendConfig, send

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    cfg = SendConfig(loss=0.05, seed=1)
    th = threading.Thread(
        target=send, args=(iter(rest_frames[:400]), ("127.0.0.1", port), cfg), daemon=True
    )
    # the receiver binds first; the sender starts 0.3 s later
    timer = threading.Timer(0.3, th.start)
    timer.start()
    code = main(["skin", "health", f"udp://127.0.0.1:{port}", "--seconds", "4.5", "--json"])
    th.join(5)
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1)
    net = out["network"]
    assert net["received"] > 600 and net["lost"] > 10
    assert 90 <= out["stream"]["rate_hz"] <= 110
    assert out["stream"]["latency_ms"]["median"] < 100


def test_bad_arguments_get_one_line(capsys):
    assert main(["skin", "health", "ftp:x"]) == 2
    assert "unknown source" in capsys.readouterr().err
    assert main(["skin", "health", "sim", "--seconds", "0"]) == 2
