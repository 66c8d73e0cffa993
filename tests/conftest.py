import pytest

from smi_console.sim.scene import Scene, SceneConfig


@pytest.fixture(scope="session")
def robot_scene_factory():
    """Builds fresh robot scenes (no hands): IK and actuator tests drive them directly."""

    def make() -> Scene:
        return Scene(SceneConfig(kind="robot"))

    return make
