"""Simple pressing objects for tests and benchmarks (the operator hand lives in hand.py).

:func:`add_palm` puts a palm-sized box (optionally with four finger capsules) in front of
a patch, as a free body with gravity compensation, and :class:`PalmDriver` pushes it with
a force and torque given in the patch frame through ``xfrc_applied``, with velocity
damping like an arm's. Force drive gives a known load, so tests can compare the measured
pad forces with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from smi_console.errors import SimulationError
from smi_console.sim import names


@dataclass(frozen=True)
class PalmConfig:
    """A palm-sized pressing object."""

    half_size: tuple[float, float, float] = (0.045, 0.05, 0.01)  # box half sizes (m), z = thickness
    mass: float = 0.4  # kg
    fingers: bool = False  # add four 7 cm finger capsules along +x (a hand-sized object)
    friction: float = 1.0  # sliding friction with the pads (skin on silicone ~ 1)
    condim: int = 3  # contact dimensionality (3: sliding friction)
    linear_damping: float = 20.0  # N s/m, velocity feedback of the driver
    angular_damping: float = 0.05  # N m s/rad


def add_palm(
    spec: mujoco.MjSpec,
    side: str,
    *,
    at: npt.ArrayLike = (0.0, 0.0),
    gap: float = 0.002,
    config: PalmConfig = PalmConfig(),  # noqa: B008 - frozen
    name: str = "palm",
    mocap: bool = False,
) -> None:
    """Add a palm facing ``side``'s patch, its face ``gap`` above the surface at ``at``.

    The palm's frame is the patch frame at rest (z = patch normal), so a force along -z
    presses it onto the patch. Call before compiling; the patch pose is that of the
    spec's default configuration.

    Args:
        spec: an uncompiled scene (from :func:`smi_console.sim.scene.build_spec`).
        side: the patch to face.
        at: ``(x, y)`` of the palm centre in the patch frame (m).
        gap: distance from the palm's face to the patch surface (m).
        config: size and contact properties.
        name: body name (the geoms are named ``{name}``, ``{name}_finger{k}``).
        mocap: make it a mocap body (moved by ``data.mocap_pos``) instead of a free body.
    """
    pos, rot = _rest_patch_pose(spec, side)
    hx, hy, hz = config.half_size
    x, y = np.asarray(at, dtype=float)
    centre = pos + rot @ np.array([x, y, gap + hz])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    body = spec.worldbody.add_body(name=name, pos=centre, quat=quat, mocap=mocap)
    if not mocap:
        body.add_freejoint(name=f"{name}_free")
        body.gravcomp = 1.0
    common = dict(
        contype=names.HAND_CONTYPE,
        conaffinity=names.HAND_CONAFFINITY,
        condim=config.condim,
        friction=[config.friction, 0.005, 0.0001],
        rgba=[0.9, 0.7, 0.6, 1.0],
    )
    n_geoms = 5 if config.fingers else 1
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, hz],
        mass=config.mass / n_geoms,
        **common,
    )
    if config.fingers:
        r = 0.8 * hz
        for k in range(4):  # fingers point along +x, flat on the surface like the palm
            fy = -hy + (k + 0.5) * 2 * hy / 4
            body.add_geom(
                name=f"{name}_finger{k}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[hx, fy, -hz + r, hx + 0.07, fy, -hz + r],
                size=[r, 0, 0],
                mass=config.mass / n_geoms,
                **common,
            )


def _rest_patch_pose(spec: mujoco.MjSpec, side: str) -> tuple[np.ndarray, np.ndarray]:
    if spec.body(names.patch_body(side)) is None:
        raise SimulationError(f"the scene has no {side} patch to press on")
    model = spec.compile()
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_kinematics(model, data)
    sid = model.site(names.patch_site(side)).id
    return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()


class PalmDriver:
    """Pushes a free palm with a force/torque in the patch's rest frame, with damping.

    Args:
        model: the compiled scene containing the palm.
        side: the patch whose rest frame the commands are in.
        name: the palm body's name.
        config: the palm's damping gains.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        side: str,
        name: str = "palm",
        config: PalmConfig = PalmConfig(),  # noqa: B008 - frozen
    ) -> None:
        self.body_id = model.body(name).id
        mount = model.body(names.patch_mount(side)).id
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        self._rot = data.xmat[mount].reshape(3, 3).copy()  # patch frame at rest -> world
        self.config = config
        self.force = np.zeros(3)  # N, patch frame
        self.torque = np.zeros(3)  # N m, patch frame, about the palm centre

    def __call__(self, data: mujoco.MjData) -> None:
        """Set ``xfrc_applied`` for the next step (use as ``before_step``)."""
        b = self.body_id
        lin = data.cvel[b, 3:]  # at the palm's centre of mass (a root body is its own subtree)
        ang = data.cvel[b, :3]
        data.xfrc_applied[b, :3] = self._rot @ self.force - self.config.linear_damping * lin
        data.xfrc_applied[b, 3:] = self._rot @ self.torque - self.config.angular_damping * ang
