import re
import subprocess
import sys

import pytest

from smi_console.cli import main

SUBCOMMANDS = (
    "generate", "dataset", "train", "evaluate", "teleop", "serve", "skin", "skin-send", "session",
    "experiment", "bench",
)  # fmt: skip


def test_help_lists_every_subcommand(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    listed = set(re.findall(r"^ {4}([\w-]+)\s", out, flags=re.MULTILINE))
    for name in SUBCOMMANDS:
        assert name in listed, f"{name} missing from --help"


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_subcommand_has_its_own_help(name, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([name, "--help"])
    assert exit_info.value.code == 0
    assert f"smi-console {name}" in capsys.readouterr().out


def test_console_script_runs_as_a_module():
    cmd = [sys.executable, "-m", "smi_console.cli", "--version"]
    r = subprocess.run(cmd, check=False, capture_output=True, text=True)
    assert r.returncode == 0 and "smi-console" in r.stdout


def test_bad_paths_and_seeds_get_one_line_not_a_traceback(tmp_path, capsys):
    from smi_console.cli import main

    cases = [
        (["generate", "--out", str(tmp_path / "g"), "--seed", "-1"], "non-negative"),
        # a folder under a file: the command cannot create it
        (["generate", "--out", str(tmp_path / "f" / "g"), "--per-class", "1",
          "--classes", "push", "--no-progress"], "writable"),
    ]  # fmt: skip
    (tmp_path / "f").write_text("a file, not a folder")
    for argv, words in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
