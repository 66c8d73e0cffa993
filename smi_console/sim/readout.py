"""Read one skin patch out of the physics: pad forces, IR proximity, MEMS acceleration.

* **Force**: the normal force on every force pad, summed from the contacts MuJoCo solved
  (``efc_force``), vectorised over all contacts; exact totals, no touch sensors.
* **Proximity**: a ray from each cell centre along its normal (the patch's own body
  excluded); the distance to the first geom hit.
* **Acceleration**: what a MEMS accelerometer at each cell measures, the specific force
  (gravity included) in the cell frame, averaged over the 10 ms output window. The patch is
  one rigid body, so every cell's value follows from the patch site's linear acceleration
  ``a``, angular velocity ``w`` and angular acceleration ``alpha``:
  ``a_i = a + alpha x r_i + w x (w x r_i)``; the window averages of ``a``, ``alpha`` and
  ``w w^T`` make the average exact.

:meth:`SkinReadout.accumulate` runs after every physics step (cheap: three sensor reads);
:meth:`SkinReadout.frame` runs once per 100 Hz output and applies the firmware.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from smi_console.errors import SimulationError
from smi_console.sim import names
from smi_console.skin.firmware import Firmware, FirmwareConfig
from smi_console.skin.frame import N_CELLS, Side, side_index
from smi_console.skin.layout import accel_sign, patch_layout

RAY_START_DEPTH_M = 0.002  # rays start this far below the surface, inside the patch body


class RawSkin(NamedTuple):
    """Physical values of one patch at one output tick.

    Attributes:
        force: ``(43, 3)`` normal force on each force pad (N, >= 0).
        distance: ``(43,)`` distance to the nearest object along each cell normal (m;
            -1 where nothing was hit).
        accel: ``(43, 3)`` window-averaged specific force in each cell frame (m/s^2),
            the left patch's x already negated (:func:`smi_console.skin.layout.accel_sign`).
    """

    force: np.ndarray
    distance: np.ndarray
    accel: np.ndarray


class SkinReadout:
    """The sensors of one patch in a compiled model.

    Args:
        model: a compiled scene that contains the patch.
        side: ``left`` or ``right``.
        firmware: sensor ranges, noise and filter.
        seed: seed of the sensor noise.

    Raises:
        UnknownNameError: ``side`` is not ``left`` or ``right``.
        SimulationError: the model has no such patch or lacks its accelerometer sensors.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        side: Side,
        firmware: FirmwareConfig = FirmwareConfig(),  # noqa: B008 - frozen, immutable
        seed: int = 0,
    ) -> None:
        side_index(side)
        self.model = model
        self.side = side
        self.firmware = Firmware(firmware, side, seed)
        self.body_id = _require(model, mujoco.mjtObj.mjOBJ_BODY, names.patch_body(side))
        self.site_id = _require(model, mujoco.mjtObj.mjOBJ_SITE, names.patch_site(side))
        self._sensor_slices = [
            _sensor_slice(model, names.accel_sensor(side), mujoco.mjtSensor.mjSENS_ACCELEROMETER),
            _sensor_slice(model, f"{side}_patch_gyro", mujoco.mjtSensor.mjSENS_GYRO),
            _sensor_slice(model, f"{side}_patch_angacc", mujoco.mjtSensor.mjSENS_FRAMEANGACC),
        ]
        lay = patch_layout(side)
        self._cell_sites = np.array(
            [
                _require(model, mujoco.mjtObj.mjOBJ_SITE, names.cell_site(side, i))
                for i in range(N_CELLS)
            ]
        )
        # Cell positions relative to the patch site, in the patch frame.
        self._r = lay.centres  # the patch site is the patch body's origin
        self._rot = lay.rotations  # cell frame -> patch frame
        self._sign = accel_sign(side)
        # pad lookup: geom id -> flat pad index (cell * 3 + k), -1 for other geoms
        self._pad_of_geom = np.full(model.ngeom, -1, dtype=np.int64)
        for j, gname in enumerate(names.pad_geoms(side)):
            self._pad_of_geom[_require(model, mujoco.mjtObj.mjOBJ_GEOM, gname)] = j
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._ray_out = np.zeros(1, dtype=np.int32)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Clear the acceleration window and the firmware state (after ``mj_resetData``)."""
        self._sum = np.zeros(9)
        self._ww = np.zeros((3, 3))
        self._n = 0
        self.firmware.reset(seed)

    def accumulate(self, data: mujoco.MjData) -> None:
        """Add the current physics step to the acceleration window (call every step)."""
        lin, gyro, angacc = self._sensor_slices
        sd = data.sensordata
        self._sum[0:3] += sd[lin]
        self._sum[3:6] += sd[angacc]
        w = sd[gyro]
        self._ww += np.outer(w, w)
        self._n += 1

    def pad_forces(self, data: mujoco.MjData) -> np.ndarray:
        """``(43, 3)`` normal force on every force pad now (N), from the solved contacts."""
        out = np.zeros(N_CELLS * 3)
        ncon = data.ncon
        if ncon == 0:
            return out.reshape(N_CELLS, 3)
        con = data.contact
        geom = con.geom[:ncon]
        adr = con.efc_address[:ncon]
        pad = np.maximum(self._pad_of_geom[geom[:, 0]], self._pad_of_geom[geom[:, 1]])
        keep = (pad >= 0) & (adr >= 0)
        if not np.any(keep):
            return out.reshape(N_CELLS, 3)
        pad, adr, dim = pad[keep], adr[keep], con.dim[:ncon][keep]
        efc = data.efc_force
        if self._elliptic:
            fn = efc[adr]
        else:
            # Pyramidal cone: the normal force is the sum over the 2 (dim - 1) edges.
            fn = np.zeros(len(adr))
            for d in np.unique(dim):
                sel = dim == d
                n_rows = 1 if d == 1 else 2 * (d - 1)
                rows = adr[sel][:, None] + np.arange(n_rows)[None, :]
                fn[sel] = efc[rows].sum(axis=1)
        np.add.at(out, pad, fn)
        return out.reshape(N_CELLS, 3)

    def distances(self, data: mujoco.MjData) -> np.ndarray:
        """``(43,)`` distance from each cell centre to the first geom along its normal (m)."""
        out = np.empty(N_CELLS)
        xpos = data.site_xpos
        xmat = data.site_xmat
        gid = self._ray_out
        for i, sid in enumerate(self._cell_sites):
            z = xmat[sid].reshape(3, 3)[:, 2]
            start = xpos[sid] - RAY_START_DEPTH_M * z
            dist = mujoco.mj_ray(self.model, data, start, z, None, 1, self.body_id, gid)
            out[i] = dist - RAY_START_DEPTH_M if dist >= 0 else -1.0
        return out

    def accelerations(self, data: mujoco.MjData) -> np.ndarray:
        """``(43, 3)`` window-averaged specific force in the cell frames (m/s^2).

        Uses the steps accumulated since the last call (or the current state if none) and
        starts a new window.
        """
        if self._n == 0:
            self.accumulate(data)
        n = self._n
        a = self._sum[0:3] / n  # patch frame (accelerometer sensor)
        rot = data.site_xmat[self.site_id].reshape(3, 3)
        alpha = rot.T @ (self._sum[3:6] / n)  # world -> patch frame
        ww = self._ww / n
        r = self._r
        acc = a[None, :] + np.cross(alpha[None, :], r) + r @ ww.T - np.trace(ww) * r
        acc = np.einsum("kji,kj->ki", self._rot, acc)  # patch frame -> cell frame (R_i^T)
        self._sum[:] = 0.0
        self._ww[:] = 0.0
        self._n = 0
        return acc * self._sign[None, :]

    def raw(self, data: mujoco.MjData) -> RawSkin:
        """Physical values now; ends the current acceleration window."""
        return RawSkin(self.pad_forces(data), self.distances(data), self.accelerations(data))

    def frame(self, data: mujoco.MjData) -> np.ndarray:
        """The ``(301,)`` float32 firmware frame in [0, 1]; ends the acceleration window."""
        raw = self.raw(data)
        return self.firmware.process(raw.force, raw.distance, raw.accel)


def _require(model: mujoco.MjModel, objtype: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise SimulationError(f"the model has no {objtype.name[6:].lower()} named {name!r}")
    return int(i)


def _sensor_slice(model: mujoco.MjModel, name: str, kind: mujoco.mjtSensor) -> slice:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if i < 0 or model.sensor_type[i] != kind:
        raise SimulationError(
            f"the model lacks the {kind.name[9:].lower()} sensor {name!r} on its patch site"
            " (scenes from smi_console.sim.scene.build_spec have it)"
        )
    adr = int(model.sensor_adr[i])
    return slice(adr, adr + 3)
