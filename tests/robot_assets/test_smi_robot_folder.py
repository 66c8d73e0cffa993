import json
import re
import subprocess
import sys
from pathlib import Path

from smi_console.paths import robot_assets_dir

ROBOT = robot_assets_dir() / "smi_robot"


def test_robot_folder_has_the_menagerie_layout():
    for name in (
        "robot.xml",
        "scene.xml",
        "bench.xml",
        "bench_left.xml",
        "patch_left.xml",
        "patch_right.xml",
        "patch_defaults.xml",
        "README.md",
        "LICENSE",
        "CHANGELOG.md",
    ):
        assert (ROBOT / name).is_file(), name
    readme = (ROBOT / "README.md").read_text()
    for section in ("Kinematic tree", "Actuators", "Patches"):
        assert section in readme
    for img in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme):
        assert (ROBOT / img).is_file(), img


def test_robot_uses_radians_and_has_a_home_keyframe():
    xml = (ROBOT / "robot.xml").read_text()
    assert 'angle="radian"' in xml
    assert '<key name="home"' in xml


def test_patch_includes_are_up_to_date_with_the_layout(tmp_path):
    script = Path(__file__).resolve().parents[2] / "scripts" / "make_patch_xml.py"
    if not script.is_file():  # installed package without the source tree
        return
    code = (
        "import json, runpy, sys; sys.argv = ['x']; "
        f"m = runpy.run_path({str(script)!r}); "
        "print(json.dumps({s: m['patch_xml'](s) for s in ('left', 'right')}))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    generated = json.loads(out)
    for side in ("left", "right"):
        on_disk = (ROBOT / f"patch_{side}.xml").read_text()
        assert generated[side].strip() == on_disk.strip(), f"patch_{side}.xml is stale"
