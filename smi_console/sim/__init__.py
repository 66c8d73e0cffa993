"""Simulation: scenes, patch supports, skin readout (and, from other modules, the operator hand)."""

from smi_console.sim.names import HAND_CONAFFINITY as HAND_CONAFFINITY
from smi_console.sim.names import HAND_CONTYPE as HAND_CONTYPE
from smi_console.sim.readout import RawSkin as RawSkin
from smi_console.sim.readout import SkinReadout as SkinReadout
from smi_console.sim.scene import SCENE_KINDS as SCENE_KINDS
from smi_console.sim.scene import Scene as Scene
from smi_console.sim.scene import SceneConfig as SceneConfig
from smi_console.sim.scene import build_spec as build_spec
from smi_console.sim.supports import SUPPORTS as SUPPORTS
from smi_console.sim.supports import SupportConfig as SupportConfig
from smi_console.sim.supports import apply_support as apply_support
from smi_console.sim.supports import support_config as support_config
