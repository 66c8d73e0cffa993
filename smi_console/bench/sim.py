"""``smi-console bench sim``: physics and skin readout speed, beside touch-sensor baselines.

For the bench scene (one patch) and the full robot (both patches read), with the right
patch pressed by a hand-sized object (palm and four fingers, force-driven: a 12 N press
with a 1 Hz sideways sway and twist), it measures physics steps per second at 1 ms, the
real-time factor, the share of one core needed for real time, and the time to produce one
3.75 s trajectory (375 frames of every patch). Speeds are per CPU second of this process
(one core; the machine may be shared), wall-clock figures beside them.

Variants, all with the same firmware:

* ``ours``: dome pads, pad loads from the solved contacts once per frame, rays at 100 Hz
  only where something is near, one accelerometer/gyro per patch.
* ``touch sensors``: the same scene read with MuJoCo sensors every step: a touch sensor
  per pad, a rangefinder and an accelerometer per cell.
* ``naive``: the first, obvious model: flat box pads (several contacts each) read with
  the same MuJoCo sensors.

Results are medians over repeats; each repeat is one trajectory.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import mujoco
import numpy as np

from smi_console.sim import Scene, SceneConfig, build_spec, names
from smi_console.sim.probes import PalmConfig, PalmDriver, add_palm
from smi_console.skin.firmware import Firmware, FirmwareConfig
from smi_console.skin.frame import N_CELLS, TRAJECTORY_STEPS
from smi_console.skin.layout import patch_layout

_HAND = PalmConfig(fingers=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``smi-console bench sim``."""
    parser.add_argument("--repeats", type=int, default=3, help="trajectories per variant (median)")


def _spec(kind: str, box_pads: bool = False) -> tuple[mujoco.MjSpec, SceneConfig, tuple[str, ...]]:
    cfg = SceneConfig(kind=kind)  # type: ignore[arg-type]
    spec = build_spec(cfg)
    sides = ("right",) if kind == "bench" else ("left", "right")
    add_palm(spec, "right", at=(-0.035, 0.0), config=_HAND, name="right_hand")
    if box_pads:
        for side in sides:
            for gname in names.pad_geoms(side):
                geom = spec.geom(gname)
                geom.type = mujoco.mjtGeom.mjGEOM_BOX
                geom.size = [0.0035, 0.0035, 0.00075]
                geom.pos = [geom.pos[0], geom.pos[1], -0.00075]
    return spec, cfg, sides


def _drivers(model: mujoco.MjModel) -> Callable[[mujoco.MjData], None]:
    drivers = [PalmDriver(model, "right", name="right_hand", config=_HAND)]

    def drive(data: mujoco.MjData) -> None:
        t = data.time
        for d in drivers:
            d.force[:] = [3.0 * np.sin(2 * np.pi * t), 1.5 * np.cos(2 * np.pi * t), -12.0]
            d.torque[2] = 0.15 * np.sin(2 * np.pi * 0.7 * t)
            d(data)

    return drive


def _add_naive_sensors(spec: mujoco.MjSpec, side: str) -> None:
    """Touch sensors on every pad, a rangefinder and an accelerometer at every cell."""
    lay = patch_layout(side)  # type: ignore[arg-type]
    body = spec.body(names.patch_body(side))
    for i in range(N_CELLS):
        for k in range(3):
            x, y, _ = lay.force_points[i, k]
            site = body.add_site(
                name=f"{side}_touch{i:02d}_{k}",
                pos=[x, y, 0.0],
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.0045, 0.0045, 0.002],
            )
            spec.add_sensor(
                name=f"{site.name}_s",
                type=mujoco.mjtSensor.mjSENS_TOUCH,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                objname=site.name,
            )
    for i in range(N_CELLS):
        cell = names.cell_site(side, i)
        for kind in (mujoco.mjtSensor.mjSENS_RANGEFINDER, mujoco.mjtSensor.mjSENS_ACCELEROMETER):
            sensor = spec.add_sensor(
                name=f"{cell}_{int(kind)}",
                type=kind,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                objname=cell,
            )
            if kind == mujoco.mjtSensor.mjSENS_RANGEFINDER:
                sensor.intprm[0] = 1 << int(mujoco.mjtRayDataField.mjRAYDATA_DIST)  # distance only


def _run_ours(kind: str, steps: int) -> dict[str, float]:
    spec, cfg, sides = _spec(kind)
    scene = Scene(cfg, spec)
    drive = _drivers(scene.model)
    scene.step(200, drive)  # make contact first
    frames = steps // cfg.steps_per_frame
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(frames):
        scene.step_frame(drive)
    return {
        "wall": time.perf_counter() - wall,
        "cpu": time.process_time() - cpu,
        "ncon": scene.data.ncon,
    }


def _run_sensors(kind: str, steps: int, box_pads: bool) -> dict[str, float]:
    spec, cfg, sides = _spec(kind, box_pads)
    for side in sides:
        _add_naive_sensors(spec, side)
    model = spec.compile()
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    drive = _drivers(model)
    firmware = {s: Firmware(FirmwareConfig(), s) for s in sides}  # type: ignore[arg-type]
    slices = {}
    for s in sides:
        touch = [
            model.sensor(f"{s}_touch{i:02d}_{k}_s").adr[0] for i in range(N_CELLS) for k in range(3)
        ]
        rng = [
            model.sensor(f"{names.cell_site(s, i)}_{int(mujoco.mjtSensor.mjSENS_RANGEFINDER)}").adr[
                0
            ]
            for i in range(N_CELLS)
        ]
        acc = [
            model.sensor(
                f"{names.cell_site(s, i)}_{int(mujoco.mjtSensor.mjSENS_ACCELEROMETER)}"
            ).adr[0]
            for i in range(N_CELLS)
        ]
        slices[s] = (np.array(touch), np.array(rng), np.array(acc)[:, None] + np.arange(3))
    for _ in range(200):
        drive(data)
        mujoco.mj_step(model, data)
    frames = steps // cfg.steps_per_frame
    acc_sum = {s: np.zeros((N_CELLS, 3)) for s in sides}
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(frames):
        for _ in range(cfg.steps_per_frame):
            drive(data)
            mujoco.mj_step(model, data)
            for s in sides:
                acc_sum[s] += data.sensordata[slices[s][2]]
        for s in sides:
            touch, rng, _ = slices[s]
            force = data.sensordata[touch].reshape(N_CELLS, 3)
            firmware[s].process(force, data.sensordata[rng], acc_sum[s] / cfg.steps_per_frame)
            acc_sum[s][:] = 0.0
    return {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu, "ncon": data.ncon}


def _touch_error(box_pads: bool) -> float:
    """Relative error of the touch-sensor total against the exact pad loads, one pressed state."""
    spec, cfg, _ = _spec("bench", box_pads)
    _add_naive_sensors(spec, "right")
    scene = Scene(cfg, spec)
    scene.step(500, _drivers(scene.model))
    exact = scene.readout("right").pad_forces(scene.data).sum()
    m = scene.model
    touch = sum(
        scene.data.sensordata[m.sensor(f"right_touch{i:02d}_{k}_s").adr[0]]
        for i in range(N_CELLS)
        for k in range(3)
    )
    return float(touch / exact - 1.0)


def _summary(runs: list[dict[str, float]], steps: int, timestep: float) -> dict[str, float]:
    wall = statistics.median(r["wall"] for r in runs)
    cpu = statistics.median(r["cpu"] for r in runs)
    return {
        "steps_per_cpu_s": steps / cpu,
        "real_time_factor": steps * timestep / cpu,
        "core_share_for_real_time": cpu / (steps * timestep),
        "trajectory_cpu_s": cpu * TRAJECTORY_STEPS * 10 / steps,
        "steps_per_wall_s": steps / wall,
        "contacts": statistics.median(r["ncon"] for r in runs),
    }


def run(args: argparse.Namespace) -> dict:
    """Run the benchmark; returns the result table."""
    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    steps = 500 if quick else TRAJECTORY_STEPS * 10
    result: dict[str, dict] = {}
    for kind in ("bench", "robot"):
        ours = _summary([_run_ours(kind, steps) for _ in range(repeats)], steps, 0.001)
        touch = _summary([_run_sensors(kind, steps, False) for _ in range(repeats)], steps, 0.001)
        naive = _summary([_run_sensors(kind, steps, True) for _ in range(repeats)], steps, 0.001)
        row: dict = {
            "ours": ours,
            "touch sensors (dome pads)": touch,
            "naive (box pads, touch sensors)": naive,
        }
        row["speedup_vs_touch_sensors"] = ours["steps_per_cpu_s"] / touch["steps_per_cpu_s"]
        row["speedup_vs_naive"] = ours["steps_per_cpu_s"] / naive["steps_per_cpu_s"]
        if kind == "bench":
            row["target"] = ">= 4000 steps/s on one core and >= 3x naive"
            row["meets_target"] = bool(
                ours["steps_per_cpu_s"] >= 4000 and row["speedup_vs_naive"] >= 3
            )
        else:
            row["target"] = "real time with <= 30 % of a core"
            row["meets_target"] = bool(ours["core_share_for_real_time"] <= 0.30)
        result[kind] = row
    result["touch_sensor_total_error"] = {
        "dome pads": _touch_error(False),
        "box pads": _touch_error(True),
    }
    result["settings"] = {
        "timestep_s": 0.001,
        "repeats": repeats,
        "steps_per_repeat": steps,
        "quick": quick,
    }
    return result
