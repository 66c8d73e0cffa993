"""Skin patches: frame schema, cell layout and mirror map, firmware emulation, pseudo-force."""

from smi_console.skin.firmware import Firmware as Firmware
from smi_console.skin.firmware import FirmwareConfig as FirmwareConfig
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
from smi_console.skin.pseudo_force import K_F as K_F
from smi_console.skin.pseudo_force import calibrate_k_f as calibrate_k_f
from smi_console.skin.pseudo_force import pseudo_force as pseudo_force
