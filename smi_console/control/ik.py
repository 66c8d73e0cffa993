"""QP inverse kinematics of both arms with mink (solver daqp), base frozen.

One QP per control step solves both arms together (12 DOF, see :mod:`.ik_model`): a
:class:`mink.FrameTask` per end effector tracks a target pose integrated from the commanded
twist, a :class:`mink.PostureTask` pulls gently toward the home posture, and the limits
(joint ranges, joint speeds, collision avoidance between the two arms and between each arm
and the torso/base) are built once.

Twists are expressed in the **command frame**: axes of the robot base (x forward, y left,
z up), origin at the end effector; ``v`` moves the end effector, ``w`` turns it about
itself. The target never runs ahead of the reached pose by more than ``max_lead_m`` /
``max_lead_rad``, so reversing a command acts at once even at a joint limit.

A step that the solver cannot solve, or whose result would leave the joint ranges, is not
applied: the last safe joint positions are held, the targets are reset to the held pose and
the failure is reported in :class:`IKResult`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import mink
import mujoco
import numpy as np
import qpsolvers

from smi_console.errors import ConfigError, ShapeError

from .collision import collision_pairs, min_distance
from .ik_model import ARM_DOF, ArmModel, extract_arm_model

QPSolver = Literal["daqp", "quadprog", "osqp", "proxqp"]


@dataclass(frozen=True)
class IKConfig:
    """Weights and limits of the arm IK.

    Attributes:
        solver: qpsolvers backend.
        position_cost: frame task weight on position (per m).
        orientation_cost: frame task weight on orientation (per rad).
        posture_cost: posture task weight toward the home joint positions (per rad).
        lm_damping: Levenberg-Marquardt damping of the frame tasks (keeps singularities tame).
        damping: global damping of the QP on joint velocities.
        max_joint_velocity: joint speed limit in IK (rad/s).
        limit_margin: distance kept from every joint limit (rad).
        collision_min_distance: closest allowed distance between checked geoms (m).
        collision_detection_distance: geoms farther apart than this are not constrained (m).
        collision_gain: fraction of the gap beyond ``collision_min_distance`` a pair may
            close in one step (mink 1.3 divides its bound by ``dt`` although the QP solves
            for displacements, so the limit's gain is set to this times ``dt``).
        max_lead_m: largest distance the target may run ahead of the reached position (m).
        max_lead_rad: largest angle the target may run ahead of the reached orientation.
        collision_avoidance: add the collision avoidance limit (off only to show its effect).
        rebuild_limits: rebuild the limits every call (the naive baseline of the benchmark).
    """

    solver: QPSolver = "daqp"
    position_cost: float = 1.0
    orientation_cost: float = 0.3
    posture_cost: float = 1e-3
    lm_damping: float = 1e-2
    damping: float = 1e-4
    max_joint_velocity: float = 2.0
    limit_margin: float = 0.02
    collision_min_distance: float = 0.03
    collision_detection_distance: float = 0.12
    collision_gain: float = 0.5
    max_lead_m: float = 0.03
    max_lead_rad: float = 0.25
    collision_avoidance: bool = True
    rebuild_limits: bool = False

    def __post_init__(self) -> None:
        if min(self.position_cost, self.orientation_cost, self.posture_cost) < 0:
            raise ConfigError("IK costs must be >= 0")
        if self.max_joint_velocity <= 0 or self.max_lead_m <= 0 or self.max_lead_rad <= 0:
            raise ConfigError("max_joint_velocity, max_lead_m and max_lead_rad must be > 0")
        if self.collision_detection_distance <= self.collision_min_distance:
            raise ConfigError("collision_detection_distance must exceed collision_min_distance")


@dataclass(frozen=True)
class IKResult:
    """The outcome of one IK step.

    Attributes:
        q: ``(n_sides, 6)`` joint position targets (the held ones if not ``ok``).
        ok: the step was solved and applied.
        message: why it was not (empty when ``ok``).
        position_error: per side, distance target - reached after the step (m).
        rotation_error: per side, angle target - reached after the step (rad).
        solve_s: wall time of the step (s).
    """

    q: np.ndarray
    ok: bool
    message: str
    position_error: np.ndarray
    rotation_error: np.ndarray
    solve_s: float


class DualArmIK:
    """Differential IK of both arms in the robot's base frame (see the module docstring).

    Args:
        robot_model: the compiled robot (or a scene containing it).
        robot_data: a state of it (with kinematics) that fixes the finger poses and the
            initial joint positions.
        config: weights and limits.
        sides: the arms to control.
    """

    def __init__(
        self,
        robot_model: mujoco.MjModel,
        robot_data: mujoco.MjData,
        config: IKConfig | None = None,
        sides: tuple[str, ...] = ("left", "right"),
    ) -> None:
        self.config = cfg = config or IKConfig()
        self.arms: ArmModel = extract_arm_model(robot_model, robot_data, sides)
        self.model = self.arms.model
        self.sides = self.arms.sides
        self.configuration = mink.Configuration(self.model)
        self.frame_tasks = [
            mink.FrameTask(
                f"{s}_ee",
                "site",
                position_cost=cfg.position_cost,
                orientation_cost=cfg.orientation_cost,
                lm_damping=cfg.lm_damping,
            )
            for s in self.sides
        ]
        self.posture = mink.PostureTask(self.model, cost=cfg.posture_cost)
        self._tasks = [*self.frame_tasks, self.posture]
        self._site_ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"{s}_ee") for s in self.sides
        ]
        self.failures = 0
        self.last_failure = ""
        self.configuration.update(self.robot_q(robot_data.qpos).reshape(-1))
        self.pairs = self._collision_pairs()
        self.limits = self._build_limits()
        self.reset(robot_data.qpos)
        self.home_q = self.q.copy()
        self.posture.set_target(self.configuration.q)

    # -- setup -------------------------------------------------------------------------
    def _collision_pairs(self) -> list[tuple[list[str], list[str]]]:
        return collision_pairs(
            self.arms, self.configuration.data, self.config.collision_min_distance + 0.01
        )

    def _build_limits(self) -> list[mink.Limit]:
        cfg = self.config
        names = [
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
            for j in range(self.model.njnt)
        ]
        limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model, min_distance_from_limits=cfg.limit_margin),
            mink.VelocityLimit(self.model, {n: cfg.max_joint_velocity for n in names}),
        ]
        if self.pairs and cfg.collision_avoidance:
            limits.append(
                mink.CollisionAvoidanceLimit(
                    self.model,
                    self.pairs,
                    gain=cfg.collision_gain * 0.01,
                    minimum_distance_from_collisions=cfg.collision_min_distance,
                    collision_detection_distance=cfg.collision_detection_distance,
                )
            )
        return limits

    # -- state -------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """``(n_sides, 6)`` current (last safe) joint positions."""
        return self.configuration.q.reshape(len(self.sides), ARM_DOF).copy()

    def robot_q(self, robot_qpos: np.ndarray) -> np.ndarray:
        """The arm joints of a robot ``qpos`` as ``(n_sides, 6)``."""
        return np.asarray(robot_qpos)[self.arms.robot_qpos_adr]

    def reset(self, robot_qpos: np.ndarray | None = None) -> None:
        """Take the arm joints from ``robot_qpos`` (default: keep) and aim at the current poses."""
        if robot_qpos is not None:
            self.configuration.update(self.robot_q(robot_qpos).reshape(-1))
        self._last_safe = self.configuration.q.copy()
        self._wxyz_xyz = np.zeros((len(self.sides), 7))
        self._target_pos = np.zeros((len(self.sides), 3))
        self._target_quat = np.zeros((len(self.sides), 4))
        for k, task in enumerate(self.frame_tasks):
            self._target_pos[k], self._target_quat[k] = self._reached(k)
            task.set_target(mink.SE3(np.concatenate([self._target_quat[k], self._target_pos[k]])))

    def ee_pose(self, side: str) -> mink.SE3:
        """Pose of ``{side}_ee`` in the base frame at the IK's joint positions."""
        return self.configuration.get_transform_frame_to_world(f"{side}_ee", "site")

    def target(self, side: str) -> mink.SE3:
        """The current target pose of ``side`` (base frame)."""
        return self.frame_tasks[self.sides.index(side)].transform_target_to_world

    # -- step --------------------------------------------------------------------------
    def _reached(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Position and wxyz quaternion of end effector ``k`` at the IK's joint positions."""
        data = self.configuration.data
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, data.site_xmat[self._site_ids[k]])
        return data.site_xpos[self._site_ids[k]].copy(), quat

    def _advance_targets(self, twists: np.ndarray, dt: float) -> None:
        cfg = self.config
        data = self.configuration.data
        rel, vel, neg, turn = np.empty(4), np.empty(3), np.empty(4), np.empty(4)
        r_quat = np.empty(4)
        for k, task in enumerate(self.frame_tasks):
            pos, quat = self._target_pos[k], self._target_quat[k]
            pos += twists[k, :3] * dt
            w = twists[k, 3:]
            wn = math.sqrt(float(w @ w))
            if wn > 0:  # rotate about the end effector, w in base axes: q <- exp(w dt) q
                mujoco.mju_axisAngle2Quat(turn, w / wn, wn * dt)
                mujoco.mju_mulQuat(quat, turn, quat.copy())
                mujoco.mju_normalize4(quat)
            sid = self._site_ids[k]
            r_pos = data.site_xpos[sid]
            mujoco.mju_mat2Quat(r_quat, data.site_xmat[sid])
            lead = pos - r_pos
            n = math.sqrt(float(lead @ lead))
            if n > cfg.max_lead_m:
                pos[:] = r_pos + lead * (cfg.max_lead_m / n)
            mujoco.mju_negQuat(neg, r_quat)
            mujoco.mju_mulQuat(rel, neg, quat)
            mujoco.mju_quat2Vel(vel, rel, 1.0)
            a = math.sqrt(float(vel @ vel))
            if a > cfg.max_lead_rad:
                mujoco.mju_axisAngle2Quat(turn, vel / a, cfg.max_lead_rad)
                mujoco.mju_mulQuat(quat, r_quat, turn)
            self._wxyz_xyz[k, :4] = quat
            self._wxyz_xyz[k, 4:] = pos
            task.set_target(mink.SE3(self._wxyz_xyz[k].copy()))

    def _errors(self) -> tuple[np.ndarray, np.ndarray]:
        data = self.configuration.data
        n = len(self.sides)
        pe, re = np.zeros(n), np.zeros(n)
        rel, neg, vel, r_quat = np.empty(4), np.empty(4), np.empty(3), np.empty(4)
        for k in range(n):
            sid = self._site_ids[k]
            d = self._target_pos[k] - data.site_xpos[sid]
            pe[k] = math.sqrt(float(d @ d))
            mujoco.mju_mat2Quat(r_quat, data.site_xmat[sid])
            mujoco.mju_negQuat(neg, r_quat)
            mujoco.mju_mulQuat(rel, neg, self._target_quat[k])
            mujoco.mju_quat2Vel(vel, rel, 1.0)
            re[k] = math.sqrt(float(vel @ vel))
        return pe, re

    def min_distance(self) -> float:
        """Smallest distance between the checked geom pairs at the IK's joint positions (m)."""
        return min_distance(self.model, self.configuration.data, self.limits)

    def step(self, twists: np.ndarray, dt: float) -> IKResult:
        """Advance the targets by ``twists`` ``(n_sides, 6)`` ``[v, w]`` for ``dt`` s and solve."""
        t0 = time.perf_counter()
        twists = np.asarray(twists, dtype=np.float64)
        if twists.shape != (len(self.sides), 6):
            raise ShapeError(f"twists: expected ({len(self.sides)}, 6), got {twists.shape}")
        if dt <= 0:
            raise ConfigError(f"dt must be > 0 s, got {dt}")
        self._advance_targets(twists, dt)
        limits = self._build_limits() if self.config.rebuild_limits else self.limits
        for lim in limits:
            if isinstance(lim, mink.CollisionAvoidanceLimit):
                lim.gain = self.config.collision_gain * dt
        ok, message = True, ""
        try:
            problem = mink.build_ik(
                self.configuration,
                self._tasks,
                dt,
                damping=self.config.damping,
                limits=limits,
            )
            solution = qpsolvers.solve_problem(problem, solver=self.config.solver)
            if not solution.found:
                raise mink.NoSolutionFound(self.config.solver)
            q_new = self.configuration.integrate(solution.x / dt, dt)
            lo, hi = self.model.jnt_range[:, 0], self.model.jnt_range[:, 1]
            if not np.all(np.isfinite(q_new)):
                ok, message = False, "IK produced non-finite joint positions"
            elif np.any(q_new < lo - 1e-9) or np.any(q_new > hi + 1e-9):
                bad = int(np.argmax(np.maximum(lo - q_new, q_new - hi)))
                ok, message = False, f"IK step would leave the range of joint {bad}"
        except mink.NoSolutionFound as exc:
            ok, message = False, f"IK found no solution: {exc}"
        if ok:
            self.configuration.update(q_new)
            self._last_safe = q_new.copy()
        else:
            self.failures += 1
            self.last_failure = message
            self.configuration.update(self._last_safe)
            self.reset()
        pe, re = self._errors()
        return IKResult(
            q=self.q,
            ok=ok,
            message=message,
            position_error=pe,
            rotation_error=re,
            solve_s=time.perf_counter() - t0,
        )
