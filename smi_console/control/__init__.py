"""Teleoperation: mapping (eqs. 9-10), safety, QP inverse kinematics, wheels, the live loop.

See docs/teleop.md for the command frames, the rates and the loop's API.
"""

from smi_console.control.classifier import Classifier as Classifier
from smi_console.control.commands import EStop as EStop
from smi_console.control.commands import Inject as Inject
from smi_console.control.commands import Intent as Intent
from smi_console.control.commands import Poke as Poke
from smi_console.control.commands import Release as Release
from smi_console.control.commands import ResetScene as ResetScene
from smi_console.control.commands import StopInject as StopInject
from smi_console.control.commands import SwapModel as SwapModel
from smi_console.control.commands import Teleop as Teleop
from smi_console.control.force import force_magnitude as force_magnitude
from smi_console.control.force import pseudo_force_vector as pseudo_force_vector
from smi_console.control.frames import twist_in_base as twist_in_base
from smi_console.control.ik import DualArmIK as DualArmIK
from smi_console.control.ik import IKConfig as IKConfig
from smi_console.control.ik import IKResult as IKResult
from smi_console.control.loop import LoopConfig as LoopConfig
from smi_console.control.loop import TeleopLoop as TeleopLoop
from smi_console.control.mapping import COMMAND_NAMES as COMMAND_NAMES
from smi_console.control.mapping import Mapper as Mapper
from smi_console.control.mapping import MappingConfig as MappingConfig
from smi_console.control.mapping import map_command as map_command
from smi_console.control.safety import SafetyConfig as SafetyConfig
from smi_console.control.safety import SafetyEvent as SafetyEvent
from smi_console.control.safety import SafetyMonitor as SafetyMonitor
from smi_console.control.safety import SafetyState as SafetyState
from smi_console.control.script import run_script as run_script
from smi_console.control.snapshot import Snapshot as Snapshot
