import subprocess
import sys

from smi_console.cli import main


def test_help_lists_subcommands(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "bench" in out


def test_console_script_runs_as_a_module():
    cmd = [sys.executable, "-m", "smi_console.cli", "--version"]
    r = subprocess.run(cmd, check=False, capture_output=True, text=True)
    assert r.returncode == 0 and "smi-console" in r.stdout
