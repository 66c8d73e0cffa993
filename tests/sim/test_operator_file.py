"""Operator profiles as TOML files: round trips, the example, one-line errors, resolution."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

import pytest

from smi_console.data.generate import GenerateConfig, draw_schedule, plan_jobs
from smi_console.errors import ConfigError, UnknownNameError
from smi_console.sim.hand import HandProfile
from smi_console.sim.operator_file import (
    HAND_FIELDS,
    OFF_HAND_FIELDS,
    OPERATOR_FIELDS,
    TOP_KEYS,
    load_operator_file,
    operator_from_toml,
    operator_to_toml,
)
from smi_console.sim.operators import (
    OPERATORS,
    OffHand,
    Operator,
    get_operator,
    operator_name,
    parse_operators,
)

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "operators" / "erin.toml"
DOC = ROOT / "docs" / "operators.md"


def test_the_tables_describe_every_field_of_the_dataclasses():
    assert {f.name for f in dataclasses.fields(Operator)} == set(TOP_KEYS)
    assert {f.name for f in dataclasses.fields(HandProfile)} == set(HAND_FIELDS)
    assert {f.name for f in dataclasses.fields(OffHand)} == set(OFF_HAND_FIELDS)


@pytest.mark.parametrize("name", sorted(OPERATORS))
def test_every_builtin_operator_survives_a_toml_round_trip(name, tmp_path):
    op = OPERATORS[name]
    text = operator_to_toml(op)
    assert operator_from_toml(text) == op
    # through a file too (under a name of its own: a file may not reuse a built-in name)
    copy = dataclasses.replace(op, name=f"{name}-copy")
    path = tmp_path / "copy.toml"
    path.write_text(operator_to_toml(copy))
    assert load_operator_file(path) == copy
    assert get_operator(str(path)) == copy
    # every line that sets a value says its unit or meaning
    values = [ln for ln in text.splitlines() if "=" in ln and not ln.startswith("#")]
    assert len(values) == len(OPERATOR_FIELDS) + len(HAND_FIELDS) + len(OFF_HAND_FIELDS) + 2
    assert all("  # " in ln for ln in values)


def test_the_example_file_loads_sets_every_key_and_differs_from_every_builtin():
    op = get_operator(str(EXAMPLE))
    assert op.name == "erin" and op.name not in OPERATORS
    for builtin in OPERATORS.values():
        assert op != builtin
        assert op.hand != builtin.hand
        assert (op.force, op.speed, op.offset) != (builtin.force, builtin.speed, builtin.offset)
    # smaller than the default hand, a firmer and faster press, a habitual offset
    assert op.hand.palm_length < HandProfile().palm_length
    assert op.force > Operator("x").force and op.speed > 1.0 and op.offset != (0.0, 0.0)
    doc = tomllib.loads(EXAMPLE.read_text())
    assert set(doc) == set(TOP_KEYS)
    assert set(doc["hand"]) == set(HAND_FIELDS) and set(doc["off_hand"]) == set(OFF_HAND_FIELDS)


def test_the_second_example_is_further_from_the_builtins_than_erin():
    op = get_operator(str(EXAMPLE.parent / "farid.toml"))
    assert op.name == "farid" and op.name not in OPERATORS
    # outside the built-ins' force (8-18 N) and speed (0.85-1.25) ranges, a large hand,
    # the other hand dominant, small gestures, placed high toward the outside edge
    assert op.force < min(b.force for b in OPERATORS.values())
    assert op.speed < min(b.speed for b in OPERATORS.values())
    assert op.hand.palm_length > max(b.hand.palm_length for b in OPERATORS.values())
    assert op.dominant == "left" and op.amplitude < 1.0 and min(op.offset) > 0.0
    doc = tomllib.loads((EXAMPLE.parent / "farid.toml").read_text())
    assert set(doc) == set(TOP_KEYS)


def test_missing_keys_take_the_dataclass_defaults_and_the_stem_is_the_name(tmp_path):
    path = tmp_path / "frida.toml"
    path.write_text("force = 15\n[hand]\npalm_width = 0.08\n")
    op = load_operator_file(path)
    assert op == Operator("frida", hand=HandProfile(palm_width=0.08), force=15.0)
    assert isinstance(op.force, float)
    assert operator_from_toml('name = "g"') == Operator("g")


def test_the_docs_give_every_key_its_unit_default_and_range():
    text = DOC.read_text()
    for section, specs in (("Top level", OPERATOR_FIELDS), ("[hand]", HAND_FIELDS),
                           ("[off_hand]", OFF_HAND_FIELDS)):  # fmt: skip
        part = text[text.index(f"### {'`' + section + '`' if '[' in section else section}") :]
        part = part[: part.index("\n\n", part.index("|---|"))]
        for key, spec in specs.items():
            row = next((ln for ln in part.splitlines() if ln.startswith(f"| `{key}` |")), None)
            assert row is not None, (section, key)
            assert spec.interval() in row, (section, key, spec.interval())
            assert (spec.unit or "-") == row.split("|")[2].strip().split(" (")[0], (key, row)
    assert "docs/operators/erin.toml" in text and "smi-console generate" in text


BAD = [
    # (file name, text, words the one-line message must contain)
    ("e.toml", "forse = 3", ["unknown field 'forse' at the top level", "valid: name, force,"]),
    ("e.toml", "[hand]\npalm_lenght = 0.09", ["unknown field 'palm_lenght' in [hand]",
                                              "valid: palm_length, palm_width"]),
    ("e.toml", "palm_length = 0.09", ["'palm_length'", "belongs in the [hand] table"]),
    ("e.toml", "[off_hand]\ntremor_g = 0.01", ["unknown field 'tremor_g' in [off_hand]"]),
    ("e.toml", 'force = "12"', ["force must be a number in (0, 40] N", "'12' (a string)"]),
    ("e.toml", "speed = true", ["speed must be a number", "(a boolean)"]),
    ("e.toml", "offset = 0.01", ["offset must be an array of 2 numbers", "(a number)"]),
    ("e.toml", "hand = 3", ["hand must be a table", "(a number)"]),
    ("e.toml", "[hand]\npalm_width = -0.08", ["hand.palm_width = -0.08 is out of range",
                                             "(0, 0.13] m"]),
    ("e.toml", "force = 0", ["force = 0 is out of range", "(0, 40] N"]),
    ("e.toml", "force = nan", ["force = nan is out of range"]),
    ("e.toml", "tremor_g = 0.05", ["tremor_g = 0.05 is out of range", "[0.0015, 0.035] g",
                                   "Wade"]),
    ("e.toml", "tremor_hz = 70", ["tremor_hz = 70 is out of range", "[4, 12] Hz"]),
    ("e.toml", "onset = [0.0, 4.0]", ["onset = [0.0, 4.0] is out of range", "[0, 3] s"]),
    ("e.toml", "onset = [0.2, 0.1]", ["onset = [0.2, 0.1]", "min <= max"]),
    ("e.toml", 'dominant = "both"', ['dominant must be "left" or "right"', "'both'"]),
    ("e.toml", "[hand]\nfinger_lengths = [0.07, 0.08, 0.07]",
     ["hand.finger_lengths must be an array of 4 numbers", "index, middle, ring, little",
      "(an array of 3)"]),
    ("e.toml", "[hand]\nfinger_radius = 0.012", ["finger_radius = 0.012 m is too thick",
                                                "palm_width / 8"]),
    ("alice.toml", "force = 10", ["the name 'alice' is taken by the built-in operator 'alice'",
                                  'set name = "..."']),
    ("e.toml", 'name = "Bruno"', ["the name 'Bruno' is taken by the built-in operator 'bruno'"]),
    ("e.toml", 'name = "default"', ["name 'default' is reserved"]),
    ("e.toml", 'name = "erin smith"', ["name 'erin smith' is not valid", "letters, digits"]),
    ("e.toml", "name = 3", ["name must be a string", "(a number)"]),
    ("e.v2.toml", "force = 10", ["name 'e.v2' is not valid", 'set name = "..."']),
    ("e.toml", "force = \n", ["not valid TOML", "line 1"]),
    ("e.toml", "[hand\n", ["not valid TOML"]),
]  # fmt: skip


@pytest.mark.parametrize(("filename", "text", "words"), BAD, ids=[b[1][:30] for b in BAD])
def test_a_bad_file_gets_one_clear_line_naming_the_file_and_the_key(
    tmp_path, filename, text, words
):
    path = tmp_path / filename
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        get_operator(str(path))
    message = str(info.value)
    assert message.startswith(f"operator file {path}"), message
    assert "\n" not in message, message
    for w in words:
        assert w in message, (w, message)


def test_a_missing_file_says_what_to_give_instead(tmp_path):
    words = r"operator file .*nobody\.toml not found; give a built-in operator \(alice, bruno, chen"
    with pytest.raises(ConfigError, match=words):
        get_operator(str(tmp_path / "nobody.toml"))
    with pytest.raises(
        UnknownNameError, match=re.escape("valid: alice, bruno, chen, dana, PATH.toml")
    ):
        get_operator("erin")  # a name without .toml is a built-in name


def test_an_edited_file_is_read_again(tmp_path):
    path = tmp_path / "gus.toml"
    path.write_text("force = 10")
    assert get_operator(str(path)).force == 10.0
    path.write_text("force = 11.5")
    assert get_operator(str(path)).force == 11.5


def test_parse_operators_takes_paths_and_rejects_two_profiles_of_one_name(tmp_path):
    example = str(EXAMPLE)
    assert parse_operators(f"alice, {example}") == ("alice", example)
    assert operator_name(example) == "erin" and operator_name("alice") == "alice"
    assert parse_operators(f"{example},{EXAMPLE.parent}/../operators/erin.toml")  # same profile
    other = tmp_path / "erin.toml"
    other.write_text("force = 9")
    with pytest.raises(ConfigError, match="both named 'erin' but differ"):
        parse_operators(f"{example},{other}")
    with pytest.raises(ConfigError, match="not found"):
        parse_operators(f"alice,{tmp_path / 'nobody.toml'}")


def test_the_generator_plans_and_draws_with_a_file_operator():
    config = GenerateConfig(classes=("push",), per_class=2, operators=(str(EXAMPLE),), workers=1)
    jobs = plan_jobs(config)
    assert {j.operator for j in jobs} == {str(EXAMPLE)}
    schedule = draw_schedule(jobs[0], config)[0]
    assert 5.0 < schedule.params.force < 50.0  # erin's 16 N with its 15 % spread
    with pytest.raises(ConfigError, match="not found"):
        GenerateConfig(operators=("alice", "nobody.toml"))
