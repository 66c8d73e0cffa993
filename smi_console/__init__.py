"""SMI Console: the Skin-Machine Interface, simulated, learned and teleoperated.

Layers (lower never imports upper): skin ← sim ← data ← classifier ← control ← server.
"""

from smi_console.classes import CLASS_SLUGS as CLASS_SLUGS
from smi_console.errors import SmiError as SmiError

__version__ = "0.1.0"
