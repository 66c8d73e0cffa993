"""A small kinematic model of both arms in the base frame, extracted from the robot.

The IK does not need the skin pads, the wheels, the patch supports or the free base: the
base is frozen in IK (it moves through its wheels), so the arms are solved in the base
frame. :func:`extract_arm_model` copies from the compiled robot, for each side, the chain
of bodies from ``{side}_joint1`` to the site ``{side}_ee`` (joint axes, positions, ranges,
geoms) onto a fixed torso made of the base's rigid geoms, giving a 12-DOF model whose
kinematics cost a few microseconds. Bodies hanging off the chain (fingers) keep their geoms,
frozen at the pose they have in the given state. Mesh geoms become boxes of their bounding
box (collision avoidance only needs distances).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from smi_console.errors import ControlError

ARM_DOF = 6

_PRIMITIVES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER),
    int(mujoco.mjtGeom.mjGEOM_BOX),
}


@dataclass(frozen=True)
class ArmModel:
    """The extracted model and how its parts map back to the robot.

    Attributes:
        model: the compiled 12-DOF (6 per side) kinematic model, world = robot base frame.
        sides: the sides present, in order (their joints are consecutive in ``model``).
        robot_qpos_adr: ``(n_sides, 6)`` qpos addresses of the arm joints in the robot.
        robot_dof_adr: ``(n_sides, 6)`` dof addresses of the arm joints in the robot.
        arm_geoms: per side, names of the solid geoms moving with that arm (the chain and
            what hangs off it; joint-housing cylinders left out), shoulder to hand.
        arm_geom_depth: per side, the chain index (0 = first link) each of those rides on.
        body_geoms: names of the geoms fixed to the base (torso, base, shoulders).
    """

    model: mujoco.MjModel
    sides: tuple[str, ...]
    robot_qpos_adr: np.ndarray
    robot_dof_adr: np.ndarray
    arm_geoms: dict[str, tuple[str, ...]]
    arm_geom_depth: dict[str, tuple[int, ...]]
    body_geoms: tuple[str, ...]


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int, prefix: str) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"{prefix}{i}"


def _pose(data: mujoco.MjData, body: int) -> tuple[np.ndarray, np.ndarray]:
    return data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()


def _rel(
    parent: tuple[np.ndarray, np.ndarray], pos: np.ndarray, mat: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(pos, quat wxyz) of a world pose expressed in ``parent``."""
    p0, r0 = parent
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, (r0.T @ mat).reshape(-1))
    return r0.T @ (pos - p0), quat


def _add_geom(
    spec_body: mujoco.MjsBody,
    model: mujoco.MjModel,
    gid: int,
    *,
    pos: np.ndarray,
    quat: np.ndarray,
    name: str,
    smooth: bool = False,
) -> None:
    gtype = int(model.geom_type[gid])
    if gtype == int(mujoco.mjtGeom.mjGEOM_PLANE) or gtype == int(mujoco.mjtGeom.mjGEOM_HFIELD):
        return
    size = model.geom_size[gid].copy()
    if gtype not in _PRIMITIVES:  # mesh / sdf: its bounding box
        centre, half = model.geom_aabb[gid][:3], model.geom_aabb[gid][3:]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        pos = pos + rot.reshape(3, 3) @ centre
        gtype, size = int(mujoco.mjtGeom.mjGEOM_BOX), np.maximum(half, 1e-4)
    if smooth and gtype == int(mujoco.mjtGeom.mjGEOM_BOX):
        pos, quat, gtype, size = _box_capsule(pos, quat, size)
    spec_body.add_geom(
        name=name,
        type=mujoco.mjtGeom(gtype),
        size=size,
        pos=pos,
        quat=quat,
        contype=1,
        conaffinity=1,
        density=0,
        rgba=model.geom_rgba[gid],
    )


def _box_capsule(
    pos: np.ndarray, quat: np.ndarray, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """A capsule along a box's longest axis with the radius of its second-longest.

    Box-box distances jump between faces and edges, so the collision constraint's
    linearisation fails near contact; capsule distances are smooth. The capsule covers the
    box except at the corners of its cross-section.
    """
    order = np.argsort(half)[::-1]
    radius = float(half[order[1]])
    length = max(float(half[order[0]]) - radius, 0.0)
    axis = np.zeros(3)
    axis[order[0]] = 1.0
    turn = np.empty(4)
    mujoco.mju_quatZ2Vec(turn, axis)  # capsules lie along their local z
    out = np.empty(4)
    mujoco.mju_mulQuat(out, quat, turn)
    if length <= 1e-6:
        return pos, out, int(mujoco.mjtGeom.mjGEOM_SPHERE), np.array([radius, 0.0, 0.0])
    return pos, out, int(mujoco.mjtGeom.mjGEOM_CAPSULE), np.array([radius, length, 0.0])


def _subtree(model: mujoco.MjModel, root: int) -> list[int]:
    out = [root]
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.append(b)
    return out


def _arm_chain(model: mujoco.MjModel, side: str) -> tuple[list[int], list[int], int]:
    """Joint ids, chain body ids (shoulder first) and the ee site id of one arm."""
    jids = [
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_joint{k}")
        for k in range(1, ARM_DOF + 1)
    ]
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{side}_ee")
    if min(jids) < 0 or site < 0:
        raise ControlError(
            f"robot lacks {side}_joint1..{ARM_DOF} or site {side}_ee (robot contract)"
        )
    first = int(model.jnt_bodyid[jids[0]])
    chain = [int(model.site_bodyid[site])]
    while chain[-1] != first:
        parent = int(model.body_parentid[chain[-1]])
        if parent <= 0:
            raise ControlError(f"site {side}_ee is not below {side}_joint1's body")
        chain.append(parent)
    chain.reverse()
    for b in chain:
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if j not in jids or model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
                raise ControlError(f"{side} arm chain has an unexpected joint {name}")
    return jids, chain, site


def _add_arm(
    world: mujoco.MjsBody,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    side: str,
    base_pose: tuple[np.ndarray, np.ndarray],
) -> tuple[list[int], list[int], list[tuple[str, int]]]:
    """Copy one arm onto ``world``; returns its joint ids, subtree and (geom, depth) pairs."""
    jids, chain, site = _arm_chain(model, side)
    subtree = _subtree(model, chain[0])
    root_pos, root_quat = _rel(base_pose, *_pose(data, int(model.body_parentid[chain[0]])))
    holder = world.add_body(name=f"{side}_arm_mount", pos=root_pos, quat=root_quat)
    spec_of: dict[int, mujoco.MjsBody] = {}
    for b in chain:
        body = spec_of.get(int(model.body_parentid[b]), holder).add_body(
            name=_name(model, mujoco.mjtObj.mjOBJ_BODY, b, "body"),
            pos=model.body_pos[b],
            quat=model.body_quat[b],
            mass=0.1,
            inertia=[1e-3, 1e-3, 1e-3],
            explicitinertial=True,
        )
        spec_of[b] = body
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            body.add_joint(
                name=_name(model, mujoco.mjtObj.mjOBJ_JOINT, j, "joint"),
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=model.jnt_axis[j],
                pos=model.jnt_pos[j],
                range=model.jnt_range[j],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            )
    names: list[tuple[str, int]] = []
    # chain bodies own their geoms; the rest of the subtree rides on its chain ancestor
    for b in subtree:
        anchor = b
        while anchor not in spec_of:
            anchor = int(model.body_parentid[anchor])
        anchor_pose = _pose(data, anchor)
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            pos, quat = _rel(anchor_pose, data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3))
            name = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, f"{side}_geom")
            _add_geom(spec_of[anchor], model, g, pos=pos, quat=quat, name=name, smooth=True)
            if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_CYLINDER:
                names.append((name, chain.index(anchor)))  # housings sit inside link ends
    ee = spec_of[int(model.site_bodyid[site])]
    ee.add_site(name=f"{side}_ee", pos=model.site_pos[site], quat=model.site_quat[site])
    return jids, subtree, names


def extract_arm_model(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    sides: tuple[str, ...] = ("left", "right"),
    base_body: str = "base",
) -> ArmModel:
    """Build the arms-only kinematic model (see the module docstring).

    Args:
        model: the compiled robot (or a scene containing it).
        data: a state of it with kinematics computed (fixes finger poses).
        sides: the arms to include.
        base_body: the body the IK frame is attached to.

    Raises:
        ControlError: a name of the robot contract is missing or a chain is not six
            hinges ending at the end-effector site.
    """
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base_body)
    if base < 0:
        raise ControlError(f"robot has no body {base_body!r} to freeze the IK at")
    base_pose = _pose(data, base)
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    qadr = np.zeros((len(sides), ARM_DOF), dtype=int)
    dadr = np.zeros((len(sides), ARM_DOF), dtype=int)
    arm_geoms: dict[str, list[tuple[str, int]]] = {}
    in_arm: set[int] = set()
    for s, side in enumerate(sides):
        jids, subtree, names = _add_arm(spec.worldbody, model, data, side, base_pose)
        qadr[s] = model.jnt_qposadr[jids]
        dadr[s] = model.jnt_dofadr[jids]
        in_arm.update(subtree)
        arm_geoms[side] = names
    body_geoms: list[str] = []
    weld = model.body_weldid[base]
    for b in range(1, model.nbody):
        if model.body_weldid[b] != weld or b in in_arm:
            continue
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            pos, quat = _rel(base_pose, data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3))
            name = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "body_geom")
            _add_geom(spec.worldbody, model, g, pos=pos, quat=quat, name=name)
            body_geoms.append(name)
    try:
        ik_model = spec.compile()
    except ValueError as exc:
        raise ControlError(f"could not build the IK model from the robot: {exc}") from exc
    present = {
        mujoco.mj_id2name(ik_model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(ik_model.ngeom)
    }
    return ArmModel(
        model=ik_model,
        sides=tuple(sides),
        robot_qpos_adr=qadr,
        robot_dof_adr=dadr,
        arm_geoms={s: tuple(n for n, _ in v if n in present) for s, v in arm_geoms.items()},
        arm_geom_depth={s: tuple(k for n, k in v if n in present) for s, v in arm_geoms.items()},
        body_geoms=tuple(n for n in body_geoms if n in present),
    )
