import re
import subprocess
import sys

import pytest

from smi_console.cli import main

SUBCOMMANDS = ("generate", "dataset", "train", "evaluate", "teleop", "serve", "experiment", "bench")


def test_help_lists_every_subcommand(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    listed = set(re.findall(r"^ {4}(\w+)\s", out, flags=re.MULTILINE))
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
