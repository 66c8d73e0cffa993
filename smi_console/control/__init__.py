"""Teleoperation: mapping (eqs. 9-10), safety, QP inverse kinematics, wheels, the live loop."""

from smi_console.control.force import force_magnitude as force_magnitude
from smi_console.control.mapping import COMMAND_NAMES as COMMAND_NAMES
from smi_console.control.mapping import Mapper as Mapper
from smi_console.control.mapping import MappingConfig as MappingConfig
from smi_console.control.mapping import map_command as map_command
from smi_console.control.safety import SafetyConfig as SafetyConfig
from smi_console.control.safety import SafetyEvent as SafetyEvent
from smi_console.control.safety import SafetyMonitor as SafetyMonitor
from smi_console.control.safety import SafetyState as SafetyState
