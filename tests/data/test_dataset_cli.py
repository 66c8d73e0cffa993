from __future__ import annotations

import json
import sqlite3

from smi_console.cli import main
from smi_console.data import Store


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["dataset", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_info_json_reports_counts_shape_and_ranges(store, capsys):
    store.delete(1)
    path = str(store.path)
    store.close()
    code, out, _ = _run(capsys, "info", path, "--json")
    info = json.loads(out)
    assert code == 0 and info["shape"] == [11, 375, 301] and info["n_deleted"] == 1
    assert info["counts"]["operator"] == {"alice": 3, "bob": 4, "carol": 4}
    assert sum(info["counts"]["label"].values()) == 11
    for r in info["ranges"].values():
        assert 0.0 <= r["min"] < 0.01 and 0.99 < r["max"] <= 1.0 and abs(r["mean"] - 0.5) < 0.01
    code, out, _ = _run(capsys, "info", path)
    assert code == 0 and "X (11, 375, 301)" in out and "alice 3" in out


def test_edits_and_undo_from_the_command_line(store, capsys):
    path = str(store.path)
    store.close()
    assert _run(capsys, "relabel", path, "3", "push")[0] == 0
    assert _run(capsys, "tag", path, "3", "good", "checked")[1].strip().endswith("good, checked")
    assert _run(capsys, "delete", path, "4")[0] == 0
    code, out, _ = _run(capsys, "list", path, "--label", "push")
    assert code == 0 and len(out.splitlines()) == 2 and "good,checked" in out
    for expected in ("delete", "tag", "relabel"):
        code, out, _ = _run(capsys, "undo", path)
        assert code == 0 and out.startswith(f"undid {expected} of trajectory")
    code, _, err = _run(capsys, "undo", path)
    assert code == 2 and "nothing to undo" in err
    with Store.open(path) as s:
        assert s.record(3).label != "push" and not s.record(4).deleted


def test_bad_label_on_the_command_line_lists_the_valid_ones(store, capsys):
    path = str(store.path)
    store.close()
    code, _, err = _run(capsys, "relabel", path, "3", "wave")
    assert code == 2 and "valid: torque-left" in err


def test_check_exits_nonzero_on_damage(store, capsys):
    path = str(store.path)
    store.close()
    code, out, _ = _run(capsys, "check", path)
    assert code == 0 and out.startswith("ok:")
    with sqlite3.connect(store.path / "store.sqlite") as conn:
        conn.execute("DELETE FROM signals WHERE trajectory_id = 5")
    conn.close()
    code, out, _ = _run(capsys, "check", path, "--json")
    report = json.loads(out)
    assert (
        code == 1 and not report["ok"] and "trajectory 5: signals are missing" in report["problems"]
    )
    (store.path / "store.sqlite").write_bytes(b"garbage" * 1000)
    code, out, _ = _run(capsys, "check", path)
    assert code == 1 and out.startswith("not ok")


def test_export_then_import_from_the_command_line(store, capsys, tmp_path):
    path, h = str(store.path), store.data_hash()
    store.close()
    code, out, _ = _run(capsys, "export", path, "--out", str(tmp_path / "d.npz"))
    assert code == 0 and "exported 12 trajectories" in out
    code, out, _ = _run(capsys, "import", str(tmp_path / "d.npz"), "--out", str(tmp_path / "c"))
    assert code == 0 and "imported 12" in out
    with Store.open(tmp_path / "c") as c:
        assert c.data_hash() == h
    code, _, err = _run(capsys, "import", str(tmp_path / "d.npz"), "--out", str(tmp_path / "c"))
    assert code == 2 and "already exists" in err


def test_plot_writes_a_png_strip_of_every_class(store, capsys, tmp_path):
    path = str(store.path)
    store.close()
    code, _, err = _run(capsys, "plot", path, "--out", str(tmp_path / "p.png"))
    assert code == 0, err
    png = (tmp_path / "p.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
