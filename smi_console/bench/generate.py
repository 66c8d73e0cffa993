"""``smi-console bench generate``: dataset generation throughput beside a naive baseline.

* ``ours``: :func:`smi_console.data.generate.generate` as shipped: dome pads read from the
  solved contacts once per frame, worker processes (one scene each), batched store
  writes. It generates ``--per-class`` trajectories of every class into a temporary store.
* ``baseline``: the obvious first version: flat box pads with a MuJoCo touch sensor on
  every pad plus a rangefinder and an accelerometer at every cell, all evaluated every
  physics step, in one process, same hand, motions and firmware; it runs the first job
  of every class (the same mix as ours), nothing stored.

Both report trajectories per second (wall clock), CPU seconds per trajectory, the real-
time factor (recorded seconds simulated per wall second) and the projected wall time of
the default 1038-trajectory dataset. The machine may be shared: CPU seconds per
trajectory are the figure that does not depend on other load (ours includes the worker
start-up, about 2 CPU seconds a worker, which a full run spreads over 1038 trajectories);
``projected_on_free_cores_min`` is the projection from them. Target: the default
dataset in <= 8 minutes on 2 cores (>= 8x real time).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from dataclasses import replace

import mujoco
import numpy as np

from smi_console.data.generate import PAPER_TOTAL, GenerateConfig, generate, plan_jobs, run_job
from smi_console.sim import names
from smi_console.skin.frame import N_CELLS, RATE_HZ
from smi_console.skin.layout import patch_layout

TARGET_MIN = 8.0
_QUICK_CLASSES = ("torque-left", "grab-clock", "touch-outside", "no-touch")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``smi-console bench generate``."""
    parser.add_argument("--per-class", type=int, default=2, help="trajectories per class (ours)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _naive_performer(side: str, operator: str, config: GenerateConfig):  # noqa: ANN202
    """The baseline scene: box pads, MuJoCo touch/rangefinder/accelerometer sensors per step."""
    from smi_console.sim.hand import attach_hand
    from smi_console.sim.operators import get_operator
    from smi_console.sim.performer import Performer
    from smi_console.sim.scene import Scene, SceneConfig, build_spec

    cfg = SceneConfig(support=config.support, side=side, timestep=config.timestep)  # type: ignore[arg-type]
    spec = build_spec(cfg)
    lay = patch_layout(side)  # type: ignore[arg-type]
    body = spec.body(names.patch_body(side))
    for i in range(N_CELLS):
        for k in range(3):
            pad = spec.geom(names.pad_geom(side, i, k + 1))
            pad.type = mujoco.mjtGeom.mjGEOM_BOX
            pad.size = np.array([0.0035, 0.0035, 0.00075])
            pad.pos = np.array([*lay.force_points[i, k, :2], -0.00075])
            site = body.add_site()
            site.name = f"{side}_naive_touch{i:02d}_{k}"
            site.type = mujoco.mjtGeom.mjGEOM_BOX
            site.size = np.array([0.0045, 0.0045, 0.002])
            site.pos = np.array([*lay.force_points[i, k, :2], 0.0])
            _sensor(spec, mujoco.mjtSensor.mjSENS_TOUCH, site.name)
        for kind in (mujoco.mjtSensor.mjSENS_RANGEFINDER, mujoco.mjtSensor.mjSENS_ACCELEROMETER):
            _sensor(spec, kind, names.cell_site(side, i))
    attach_hand(spec, get_operator(operator).hand, mirror=side == "left")
    return Performer(Scene(cfg, spec), side)  # type: ignore[arg-type]


def _sensor(spec: mujoco.MjSpec, kind: mujoco.mjtSensor, site: str) -> None:
    s = spec.add_sensor()
    s.name = f"{site}_naive{int(kind)}"
    s.type = kind
    s.objtype = mujoco.mjtObj.mjOBJ_SITE
    s.objname = site
    if kind == mujoco.mjtSensor.mjSENS_RANGEFINDER:
        s.intprm[0] = 1 << int(mujoco.mjtRayDataField.mjRAYDATA_DIST)  # distance only


def _summary(n: int, wall: float, cpu: float, steps: int, workers: int) -> dict[str, float]:
    rate = n / wall
    return {
        "trajectories": n,
        "workers": workers,
        "wall_s": wall,
        "trajectories_per_s": rate,
        "cpu_s_per_trajectory": cpu / n,
        "realtime_factor": rate * steps / RATE_HZ,
        "projected_default_dataset_min": PAPER_TOTAL / rate / 60.0,
    }


def run(args: argparse.Namespace) -> dict:
    """Run both variants; the result table."""
    quick = getattr(args, "quick", False)
    per_class = 1 if quick else max(1, int(getattr(args, "per_class", 2)))
    workers = max(1, int(getattr(args, "workers", 2)))
    config = GenerateConfig(per_class=per_class, workers=workers)
    if quick:
        config = replace(config, classes=_QUICK_CLASSES)
    jobs = plan_jobs(config)
    with tempfile.TemporaryDirectory(prefix="smi-bench-generate-") as tmp:
        t0, c0 = time.perf_counter(), _cpu_seconds()
        generate(config, os.path.join(tmp, "store"), progress=False)
        ours = _summary(
            len(jobs), time.perf_counter() - t0, _cpu_seconds() - c0, config.steps, workers
        )

    base_jobs = jobs[: len(config.classes)]  # one of every class, the same mix as ours
    performers: dict[tuple[str, str], object] = {}
    t0, c0 = time.perf_counter(), _cpu_seconds()
    for job in base_jobs:
        key = (job.side, job.operator)
        if key not in performers:
            performers[key] = _naive_performer(job.side, job.operator, config)
        run_job(job, config, performer=performers[key])
    base = _summary(len(base_jobs), time.perf_counter() - t0, _cpu_seconds() - c0, config.steps, 1)
    projected = ours["projected_default_dataset_min"]
    return {
        "ours": ours,
        "baseline (touch sensors, one process)": base,
        "speedup_wall": ours["trajectories_per_s"] / base["trajectories_per_s"],
        "speedup_cpu_per_trajectory": base["cpu_s_per_trajectory"] / ours["cpu_s_per_trajectory"],
        "target_default_dataset_min": TARGET_MIN,
        "target_met": bool(projected <= TARGET_MIN),
        "projected_on_free_cores_min": PAPER_TOTAL * ours["cpu_s_per_trajectory"] / workers / 60.0,
    }
