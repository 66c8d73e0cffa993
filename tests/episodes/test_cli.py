"""``smi-console episodes info|export``: tables, exit codes, one-line errors, and DIR left
byte-identical."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from smi_console.cli import main

pytest.importorskip("pyarrow")  # the export's; CI installs it with the dev tools


def digest(path: Path) -> dict[str, str]:
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


def test_info_lists_one_line_per_episode(episodes, capsys):
    (episodes / ".episode-123-456").mkdir()  # what a write killed in finish leaves
    assert main(["episodes", "info", str(episodes)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["episode", "task", "seed", "success", "frames", "duration"]
    assert lines[1].split() == ["0", "coffee", "0", "yes", "150", "1.50s"]
    assert lines[2].split() == ["1", "box", "1", "yes", "90", "0.90s"]
    assert lines[3].split() == ["2", "cart", "2", "no", "200", "2.00s"]
    assert lines[4] == "3 episodes, 2 successful, 4.4 s in all"
    assert "1 unfinished folder(s)" in lines[5] and ".episode-123-456" in lines[5]


def test_info_as_json(episodes, capsys):
    assert main(["episodes", "info", str(episodes), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["folder"], r["task"], r["frames"]) for r in rows] == [
        ("episode_000000", "coffee", 150),
        ("episode_000001", "box", 90),
        ("episode_000002", "cart", 200),
    ]
    assert rows[0]["steps"] == ["reach", "place"] and rows[0]["model"] == "default"


def test_info_on_a_missing_folder_fails_in_one_line(tmp_path, capsys):
    assert main(["episodes", "info", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no episodes folder" in err


def test_export_writes_the_dataset_and_leaves_dir_alone(episodes, tmp_path, capsys):
    before = digest(episodes)
    out = tmp_path / "lerobot"
    args = ["episodes", "export", str(episodes), "--format", "lerobot", "--out", str(out)]
    assert main([*args, "--fps", "50", "--task", "cart=push the cart to the wall"]) == 0
    text = capsys.readouterr().out
    assert "3 episodes, 220 frames at 50 Hz" in text
    assert "push the cart to the wall" in text
    assert (out / "meta" / "info.json").is_file()
    assert digest(episodes) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".lerobot")]  # no temp left

    # a second export refuses to overwrite, then --force replaces it
    first = digest(out)
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert digest(out) == first
    assert main([*args, "--force", "--fps", "100"]) == 0
    assert json.loads((out / "meta" / "info.json").read_text())["fps"] == 100
    assert digest(episodes) == before


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--fps", "30"], "valid: 1, 2, 4, 5, 10, 20, 25, 50, 100"),
        (["--task", "coffee"], "NAME=TEXT"),
    ],
)
def test_export_refuses_bad_options_in_one_line(episodes, tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    argv = ["episodes", "export", str(episodes), "--format", "lerobot", "--out", str(out)]
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not out.exists()


def test_export_never_writes_into_dir(episodes, capsys):
    before = digest(episodes)
    out = episodes / "lerobot"
    assert (
        main(["episodes", "export", str(episodes), "--format", "lerobot", "--out", str(out)]) == 2
    )
    assert "inside the episodes folder" in capsys.readouterr().err
    assert digest(episodes) == before and not out.exists()


def test_force_replaces_only_an_earlier_export(episodes, tmp_path, capsys):
    other = tmp_path / "notes"
    other.mkdir()
    (other / "todo.txt").write_text("keep me")
    argv = ["episodes", "export", str(episodes), "--format", "lerobot", "--out", str(other)]
    assert main([*argv, "--force"]) == 2
    assert "not a LeRobot dataset" in capsys.readouterr().err
    assert (other / "todo.txt").read_text() == "keep me"


def test_export_of_an_empty_folder_says_there_is_nothing(tmp_path, capsys):
    (tmp_path / "eps").mkdir()
    argv = ["episodes", "export", str(tmp_path / "eps"), "--format", "lerobot"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert "nothing to export" in capsys.readouterr().err


def test_the_cli_module_imports_neither_torch_nor_pyarrow_at_parser_time():
    code = (
        "import argparse, sys; from smi_console.cli import episodes; "
        "episodes.add_parser(argparse.ArgumentParser().add_subparsers()); "
        "print(sorted(m for m in ('torch', 'pyarrow', 'pandas', 'mujoco') if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert done.stdout.strip() == "[]"
