"""The simulated operator hand: palm, four fingers and a thumb, driven by a soft weld.

The hand is a free body welded softly to a mocap target, so moving the target moves the
hand through a spring: contact forces stay physical (the patch pushes back, the palm
tilts and slips), and pressing harder means moving the target deeper, which
:mod:`smi_console.sim.performer` does in a loop on the measured normal force.

Hand frame (at the palm's contact plane, centre of the palm): ``x`` lateral, ``y`` toward
the fingertips, ``z`` out of the back of the hand. A hand lying flat on a patch has its
frame equal to the patch frame. The canonical hand is a right hand (thumb on ``-x``);
``mirror=True`` builds its mirror image (a left hand, thumb on ``+x``) for the left patch,
so that a motion on the left patch is the exact mirror of the same motion on the right.

Geometry is a few capsules (three for the palm, three per finger, two for the thumb) to
keep the contact count low; every collision geom uses the hand collision bits of
:mod:`smi_console.sim.names`, so the hand touches only the skin pads and plate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from smi_console.errors import ConfigError, SimulationError
from smi_console.sim.names import HAND_CONAFFINITY, HAND_CONTYPE

FINGERS: tuple[str, ...] = ("index", "middle", "ring", "little", "thumb")
_SEGMENTS = (0.45, 0.30, 0.25)  # proximal, middle, distal share of a finger's length
_THUMB_SEGMENTS = (0.55, 0.45)
HAND_SOLREF = 0.015  # contact time constant of the hand's soft tissue (s)
_THUMB_REST_ANGLE = np.deg2rad(40.0)  # thumb axis from the fingers' direction, flat hand


@dataclass(frozen=True)
class HandProfile:
    """Sizes and servo gains of one operator's hand (an adult hand by default)."""

    palm_length: float = 0.095  # wrist crease to finger roots (m)
    palm_width: float = 0.085  # across the knuckles (m)
    palm_thickness: float = 0.024  # palm capsule diameter (m)
    finger_lengths: tuple[float, float, float, float] = (
        0.074,
        0.083,
        0.078,
        0.062,
    )  # index..little (m)
    thumb_length: float = 0.062  # thumb root to tip (m)
    finger_radius: float = 0.0085  # capsule radius of the proximal finger segments (m)
    palm_mass: float = 0.33  # kg; the whole hand weighs about palm + 0.2 kg
    finger_kp: float = 2.4  # finger joint servo stiffness (N m / rad): sets pinch force
    weld_timeconst: float = 0.03  # soft weld time constant (s): how stiffly the arm follows

    def __post_init__(self) -> None:
        sizes = (self.palm_length, self.palm_width, self.palm_thickness, self.thumb_length)
        if min(sizes) <= 0 or min(self.finger_lengths) <= 0 or self.finger_radius <= 0:
            raise ConfigError("HandProfile: every size must be > 0 (metres)")
        if len(self.finger_lengths) != 4:
            raise ConfigError("HandProfile.finger_lengths: give four lengths, index to little")
        if not 0.005 <= self.weld_timeconst <= 0.2:
            raise ConfigError("HandProfile.weld_timeconst must lie in [0.005, 0.2] s")


class Posture(NamedTuple):
    """Finger joint targets (rad), fingers ordered as :data:`FINGERS`.

    Attributes:
        flex: ``(5,)`` root-joint flexion (MCP); positive bends toward the palm side,
            negative lifts the finger.
        curl: ``(5,)`` flexion of the outer joints (PIP, and DIP = 0.8 x PIP; thumb IP).
        thumb_abd: thumb swing about the palm normal: 0 = beside the fingers, about 2 =
            opposed (pointing back past the wrist, to reach a far edge).
    """

    flex: np.ndarray
    curl: np.ndarray
    thumb_abd: float

    @staticmethod
    def flat() -> Posture:
        """Fingers straight, parallel and together, thumb beside them."""
        return Posture(np.zeros(5), np.zeros(5), 0.0)


def _quat_y_to(d: np.ndarray) -> np.ndarray:
    """Quaternion (wxyz) of the rotation about z taking +y to the in-plane direction ``d``."""
    ang = np.arctan2(-d[0], d[1])
    return np.array([np.cos(ang / 2), 0.0, 0.0, np.sin(ang / 2)])


def _capsule(
    body: mujoco.MjsBody,
    name: str,
    length: float,
    radius: float,
    mass: float,
    *,
    start: np.ndarray | None = None,
) -> None:
    """A capsule along the body's +y axis from ``start`` (default: the body origin)."""
    p0 = np.zeros(3) if start is None else np.asarray(start, float)
    g = body.add_geom()
    g.name = name
    g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    g.fromto = np.concatenate([p0, p0 + [0.0, length, 0.0]])
    g.size = np.array([radius, 0.0, 0.0])
    g.mass = mass
    _collides(g)


def _collides(g: mujoco.MjsGeom) -> None:
    """Skin-like contact: touches the patch only, soft enough to spread over the cells."""
    g.contype = HAND_CONTYPE
    g.conaffinity = HAND_CONAFFINITY
    g.condim = 3
    g.priority = 1  # the hand's softness decides the contact, not the hard pads
    g.friction = np.array([1.0, 0.005, 0.0001])
    g.solref = np.array([HAND_SOLREF, 1.0])
    g.solimp = np.array([0.9, 0.95, 0.002, 0.5, 2.0])
    g.rgba = np.array([0.93, 0.76, 0.65, 1.0])


def _hinge(body: mujoco.MjsBody, name: str, axis: np.ndarray, lo: float, hi: float) -> None:
    j = body.add_joint()
    j.name = name
    j.type = mujoco.mjtJoint.mjJNT_HINGE
    j.axis = axis
    j.range = np.array([lo, hi])
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.damping = np.array([0.02, 0.0, 0.0])  # MuJoCo 4: polynomial coefficients
    j.armature = 2e-4


def attach_hand(
    spec: mujoco.MjSpec,
    profile: HandProfile = HandProfile(),
    *,
    mirror: bool = False,
    name: str = "hand",
) -> None:
    """Add the hand (bodies, joints, servos, mocap target and weld) to ``spec``.

    Bodies: ``{name}_target`` (mocap), ``{name}`` (free joint ``{name}_free``), finger
    segments ``{name}_{finger}{k}``. Joints ``{name}_{finger}_j{k}`` each have a position
    actuator of the same name. The weld ``{name}_weld`` holds the hand at its target.
    Keyframes already in ``spec`` are extended with the hand's rest pose (far away).

    Args:
        spec: the uncompiled scene.
        profile: hand sizes and gains.
        mirror: build the mirror image (left hand) instead of the right hand.
        name: prefix of every element added.
    """
    if spec.body(name) is not None:
        raise SimulationError(f"attach_hand: the spec already has a body named {name!r}")
    sx = -1.0 if mirror else 1.0
    park = np.array([0.0, 0.0, 2.0])
    target = spec.worldbody.add_body()
    target.name = f"{name}_target"
    target.mocap = True
    target.pos = park
    hand = spec.worldbody.add_body()
    hand.name = name
    hand.pos = park
    hand.gravcomp = 1.0
    hand.add_freejoint().name = f"{name}_free"
    rp = profile.palm_thickness / 2
    palm = hand.add_geom()
    palm.name = f"{name}_palm"
    palm.type = mujoco.mjtGeom.mjGEOM_BOX
    palm.size = np.array([profile.palm_width / 2, profile.palm_length / 2, rp])
    palm.pos = np.array([0.0, 0.0, rp])
    palm.mass = profile.palm_mass
    _collides(palm)
    joints = _add_fingers(hand, profile, sx, name) + _add_thumb(hand, profile, sx, name)
    for jn in joints:
        act = spec.add_actuator()
        act.name = jn
        act.target = jn
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_position(kp=profile.finger_kp, kv=0.03)
        act.inheritrange = 1.0
    _add_weld(spec, profile, name)
    _extend_keys(spec, park, len(joints))


def _add_fingers(hand: mujoco.MjsBody, profile: HandProfile, sx: float, name: str) -> list[str]:
    """Four three-segment fingers along +y from the palm's far edge; their joint names."""
    joints: list[str] = []
    rf, half_w = profile.finger_radius, profile.palm_width / 2
    root_y = profile.palm_length / 2 - profile.palm_thickness / 4
    for f, length in enumerate(profile.finger_lengths):
        x = sx * (-(half_w - rf) + f * 2 * (half_w - rf) / 3)
        parent, pos = hand, np.array([x, root_y, rf])
        for k, share in enumerate(_SEGMENTS):
            seg = parent.add_body()
            seg.name = f"{name}_{FINGERS[f]}{k}"
            seg.pos = pos
            seg.gravcomp = 1.0
            lo = -0.6 if k == 0 else 0.0
            _hinge(seg, f"{name}_{FINGERS[f]}_j{k}", np.array([-1.0, 0.0, 0.0]), lo, 1.7)
            joints.append(f"{name}_{FINGERS[f]}_j{k}")
            seg_len = share * length
            _capsule(seg, f"{name}_{FINGERS[f]}{k}_geom", seg_len, rf * (1.0 - 0.07 * k), 0.012)
            parent, pos = seg, np.array([0.0, seg_len, 0.0])
    return joints


def _add_thumb(hand: mujoco.MjsBody, profile: HandProfile, sx: float, name: str) -> list[str]:
    """The thumb: a swing joint about the palm normal, then two flexing segments."""
    rf, half_w = profile.finger_radius, profile.palm_width / 2
    rest = np.array([-sx * np.sin(_THUMB_REST_ANGLE), np.cos(_THUMB_REST_ANGLE), 0.0])
    base = hand.add_body()
    base.name = f"{name}_thumb_base"
    base.pos = np.array([-sx * (half_w - rf / 2), -0.15 * profile.palm_length, rf])
    base.quat = _quat_y_to(rest)
    base.gravcomp = 1.0
    base.explicitinertial = True
    base.mass = 0.005
    base.inertia = np.full(3, 2e-7)
    _hinge(base, f"{name}_thumb_abd", np.array([0.0, 0.0, sx]), -0.3, 2.3)
    joints = [f"{name}_thumb_abd"]
    parent, pos = base, np.zeros(3)
    for k, share in enumerate(_THUMB_SEGMENTS):
        seg = parent.add_body()
        seg.name = f"{name}_thumb{k}"
        seg.pos = pos
        seg.gravcomp = 1.0
        _hinge(seg, f"{name}_thumb_j{k}", np.array([-1.0, 0.0, 0.0]), -0.3, 1.5)
        joints.append(f"{name}_thumb_j{k}")
        seg_len = share * profile.thumb_length
        _capsule(seg, f"{name}_thumb{k}_geom", seg_len, rf, 0.015)
        parent, pos = seg, np.array([0.0, seg_len, 0.0])
    return joints


def _add_weld(spec: mujoco.MjSpec, profile: HandProfile, name: str) -> None:
    """The soft weld that pulls the hand toward its mocap target."""
    weld = spec.add_equality()
    weld.name = f"{name}_weld"
    weld.type = mujoco.mjtEq.mjEQ_WELD
    weld.objtype = mujoco.mjtObj.mjOBJ_BODY
    weld.name1 = name
    weld.name2 = f"{name}_target"
    data = np.zeros(len(weld.data))
    data[6] = 1.0  # relative quaternion: identity
    data[10] = 1.0  # torque scale
    weld.data = data
    weld.solref = np.array([profile.weld_timeconst, 1.0])
    weld.solimp = np.array([0.9, 0.95, 0.001, 0.5, 2.0])


def _extend_keys(spec: mujoco.MjSpec, park: np.ndarray, n_joints: int) -> None:
    """Append the hand's rest state to keyframes defined before it was attached."""
    for key in spec.keys:
        if len(key.qpos):
            key.qpos = np.concatenate([key.qpos, park, [1.0, 0, 0, 0], np.zeros(n_joints)])
        if len(key.qvel):
            key.qvel = np.concatenate([key.qvel, np.zeros(6 + n_joints)])
        if len(key.ctrl):
            key.ctrl = np.concatenate([key.ctrl, np.zeros(n_joints)])
        if len(key.mpos):
            key.mpos = np.concatenate([key.mpos, park])
        if len(key.mquat):
            key.mquat = np.concatenate([key.mquat, [1.0, 0, 0, 0]])


class Hand:
    """Handle on an attached hand in a compiled model: set its target, posture, or place it.

    Args:
        model: a model compiled from a spec that went through :func:`attach_hand`.
        name: the prefix given to :func:`attach_hand`.
    """

    def __init__(self, model: mujoco.MjModel, name: str = "hand") -> None:
        try:
            self.body_id = model.body(name).id
            target = model.body(f"{name}_target").id
            free = model.joint(f"{name}_free")
        except KeyError:
            raise SimulationError(
                f"no hand named {name!r} in the model; build the spec with attach_hand()"
            ) from None
        self.mocap_id = int(model.body_mocapid[target])
        self.qpos_adr = int(free.qposadr[0])
        self.dof_adr = int(free.dofadr[0])
        names = [f"{name}_{f}_j{k}" for f in FINGERS[:4] for k in range(3)]
        names += [f"{name}_thumb_abd", f"{name}_thumb_j0", f"{name}_thumb_j1"]
        self.actuator_ids = np.array([model.actuator(n).id for n in names])
        jids = [model.joint(n).id for n in names]
        self.joint_qpos = model.jnt_qposadr[jids].copy()
        self.joint_dof = model.jnt_dofadr[jids].copy()
        geoms = [g for g in range(model.ngeom) if self._in_hand(model, model.geom_bodyid[g])]
        self.geom_ids = np.array(geoms)

    def _in_hand(self, model: mujoco.MjModel, body: int) -> bool:
        while body > 0:
            if body == self.body_id:
                return True
            body = int(model.body_parentid[body])
        return False

    @staticmethod
    def joint_targets(posture: Posture) -> np.ndarray:
        """The 15 joint targets (rad) for ``posture``, in actuator order."""
        flex, curl = np.asarray(posture.flex, float), np.asarray(posture.curl, float)
        fingers = np.stack([flex[:4], curl[:4], 0.8 * curl[:4]], axis=1).reshape(-1)
        return np.concatenate([fingers, [posture.thumb_abd, flex[4], curl[4]]])

    def set_target(self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        """Move the mocap target (world position and wxyz quaternion of the hand frame)."""
        data.mocap_pos[self.mocap_id] = pos
        data.mocap_quat[self.mocap_id] = quat

    def set_posture(self, data: mujoco.MjData, posture: Posture) -> None:
        """Send the finger servo targets."""
        data.ctrl[self.actuator_ids] = self.joint_targets(posture)

    def place(
        self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray, posture: Posture
    ) -> None:
        """Put the hand and its target at a pose, fingers at ``posture``, all at rest.

        Call :func:`mujoco.mj_forward` afterwards if you read positions before stepping.
        """
        self.set_target(data, pos, quat)
        data.qpos[self.qpos_adr : self.qpos_adr + 3] = pos
        data.qpos[self.qpos_adr + 3 : self.qpos_adr + 7] = quat
        data.qvel[self.dof_adr : self.dof_adr + 6] = 0.0
        targets = self.joint_targets(posture)
        data.qpos[self.joint_qpos] = targets
        data.qvel[self.joint_dof] = 0.0
        data.ctrl[self.actuator_ids] = targets

    def pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation matrix of the hand frame now."""
        return data.xpos[self.body_id].copy(), data.xmat[self.body_id].reshape(3, 3).copy()
