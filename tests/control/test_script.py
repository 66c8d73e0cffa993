import json

import pytest

from smi_console.cli import main
from smi_console.control.script import parse_script
from smi_console.errors import ConfigError, UnknownNameError


def test_a_script_parses_into_steps_with_both_patches_and_pauses():
    steps, gap = parse_script(
        {
            "gap": 0.2,
            "steps": [
                {"patch": "both", "motion": "push", "duration": 1.5, "force": 0.8},
                {"pause": 0.5},
            ],
        }
    )
    assert gap == 0.2
    assert steps[0].sides == ("left", "right") and steps[0].force == 0.8
    assert steps[1].motion is None and steps[1].duration == 0.5


@pytest.mark.parametrize(
    ("doc", "error", "match"),
    [
        ([], ConfigError, "non-empty"),
        ([{"patch": "middle", "motion": "push"}], UnknownNameError, "left, right, both"),
        ([{"motion": "wave"}], UnknownNameError, "torque-left"),
        ([{"motion": "push", "duration": -1}], ConfigError, "duration"),
        ([{"motion": "push", "force": 9}], ConfigError, "force level"),
    ],
)
def test_bad_scripts_are_rejected_with_what_is_valid(doc, error, match):
    with pytest.raises(error, match=match):
        parse_script(doc)


def test_the_teleop_command_prints_a_json_summary(tmp_path, capsys):
    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"patch": "right", "motion": "push", "duration": 0.5}]))
    assert main(["teleop", "--script", str(script), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] is None and out["steps"][0]["motion"] == "push"
    assert set(out["timing"]) >= {"physics", "sensing", "inference", "mapping", "ik"}
    assert out["trajectory"] and len(out["trajectory"][0]["commands"]) == 2
    # without a classifier nothing moves
    assert all(c == 0 for row in out["steps"][0]["mean_commands"] for c in row)


def test_the_teleop_command_reports_a_bad_script_as_an_error(tmp_path, capsys):
    script = tmp_path / "s.json"
    script.write_text("{not json")
    assert main(["teleop", "--script", str(script)]) == 2
    assert "cannot read teleop script" in capsys.readouterr().err
