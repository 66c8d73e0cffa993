"""Skin patches: frame schema, cell layout and mirror map, firmware emulation, pseudo-force."""

from smi_console.skin.frame import CHANNELS as CHANNELS
from smi_console.skin.frame import FRAME_WIDTH as FRAME_WIDTH
from smi_console.skin.frame import MODALITIES as MODALITIES
from smi_console.skin.frame import N_CELLS as N_CELLS
from smi_console.skin.frame import RATE_HZ as RATE_HZ
from smi_console.skin.frame import SIDES as SIDES
from smi_console.skin.frame import TRAJECTORY_STEPS as TRAJECTORY_STEPS
from smi_console.skin.frame import columns_for as columns_for
from smi_console.skin.frame import modality_columns as modality_columns
from smi_console.skin.frame import validate_frames as validate_frames
from smi_console.skin.layout import PatchLayout as PatchLayout
from smi_console.skin.layout import accel_sign as accel_sign
from smi_console.skin.layout import patch_layout as patch_layout
