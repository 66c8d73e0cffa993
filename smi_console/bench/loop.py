"""``smi-console bench loop``: CPU per stage of the full live loop beside a naive loop.

Both loops run the same scripted session on the robot scene (both patches touched by the
simulated hands, the classifier on both patches every 10 ms, mapping, safety, IK of both
arms, wheels and grippers, physics at 1 kHz), as fast as possible, in one process:

* **optimised**: the numpy streaming classifier, IK limits built once;
* **naive**: ``nn.LSTM`` stepped one frame at a time, IK limits rebuilt every call.

The optimised loop then also runs on its real-time thread for a few seconds, where the
real-time factor and the process CPU per wall second are measured directly.

CPU is this thread's CPU time (stages too); "core share for real time" is CPU seconds
per simulated second (1.0 = one full core); torch runs on one thread in both loops. Contact-to-command latency is measured on touches that
start from an empty patch; without ``--model`` the classifier is an untrained
paper-size network (timings are the same) and latency uses an *oracle* classifier that
knows the injected motion, so it measures the pipeline (filter, window, command rate)
without recognition time.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from smi_console.classes import CLASS_SLUGS, NO_TOUCH

TARGET_CORE_SHARE = 0.60
TARGET_IK_MS_PER_ARM = 0.2
TARGET_LATENCY_MS = 80.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", help="classifier directory (default: untrained paper-size model)")
    p.add_argument("--seconds", type=float, default=8.0, help="simulated seconds per loop")
    p.add_argument(
        "--task",
        choices=("none", "coffee", "box", "cart"),
        default="none",
        help="run on a demonstration task's scene (its objects in contact and in the physics)",
    )


class TorchStepClassifier:
    """The naive baseline: eager ``nn.LSTM`` with sequence length 1 per tick."""

    def __init__(self, model, info) -> None:
        import torch

        self.torch = torch
        self.model = model.eval()
        self.classes = tuple(info.classes)
        self.columns = torch.as_tensor(np.asarray(info.columns), dtype=torch.long)
        self.reset()

    def reset(self, side: str | None = None) -> None:
        self.state = None

    def step(self, frames: np.ndarray) -> np.ndarray:
        torch = self.torch
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(frames, np.float32))[:, self.columns][:, None, :]
            out = self.model(x, self.state, predict=False)
            self.state = out.state
            return torch.softmax(out.logits[:, 0], dim=-1).numpy()


class OracleClassifier:
    """Knows what the source injects: probability 1 on the motion while the hand touches.

    A patch reads No touch until the true pad force reaches ``touch_n``, so latency
    measured with it is the pipeline's own (filter, window, command rate, limits).
    """

    def __init__(self, source, touch_n: float = 0.5) -> None:
        self.source = source
        self.touch_n = touch_n
        self.classes = CLASS_SLUGS

    def reset(self, side: str | None = None) -> None:
        pass

    def step(self, frames: np.ndarray) -> np.ndarray:
        out = np.zeros((2, len(self.classes)))
        active = self.source.status().injecting or {}
        touching = self.source.contact_force() >= self.touch_n
        for k, side in enumerate(("left", "right")):
            play = active.get(side)
            slug = play.motion if touching[k] and play is not None else NO_TOUCH
            out[k, self.classes.index(slug)] = 1.0
        return out


def _paper_model():
    from smi_console.classifier.checkpoint import ModelInfo
    from smi_console.classifier.model import ContactLSTM, ModelConfig

    config = ModelConfig()
    model = ContactLSTM(config)
    info = ModelInfo(
        config=config,
        classes=CLASS_SLUGS,
        columns=tuple(range(301)),
        modalities=("force", "proximity", "acceleration"),
        mean=np.zeros(301, np.float32),
        std=np.ones(301, np.float32),
    )
    return model, info


_SESSION = (  # (sides, motion, seconds): both patches busy most of the time
    (("left", "right"), "push", 2.0),
    (("right",), "torque-right", 2.0),
    (("left",), "grab-clock", 2.0),
    (("left", "right"), "torque-anticlock", 2.0),
)


def _session(loop, seconds: float) -> dict[str, Any]:
    from smi_console.control.commands import Inject, StopInject
    from smi_console.control.timing import STAGES

    loop.timer.reset()
    cpu0, wall0, sim0 = time.thread_time(), time.perf_counter(), loop.scene.time
    done, k = 0.0, 0
    while done < seconds - 1e-9:
        sides, motion, dur = _SESSION[k % len(_SESSION)]
        dur = min(dur, seconds - done)
        loop.submit(Inject(sides, motion, 1.0, dur))
        loop.run(dur)
        loop.submit(StopInject())
        done += dur
        k += 1
    cpu, wall, sim = time.thread_time() - cpu0, time.perf_counter() - wall0, loop.scene.time - sim0
    stages = loop.timer.summary()
    ik = stages.get("ik", {})
    return {
        "simulated_s": sim,
        "wall_s": wall,
        "real_time_factor": sim / wall,
        "core_share_for_real_time": cpu / sim,
        "cpu_share_per_stage": {n: v["total_s"] / sim for n, v in stages.items() if n in STAGES},
        "ms_per_tick": {n: v["mean_ms"] for n, v in stages.items() if n in STAGES},
        "ik_ms_per_arm_p50": ik.get("p50_ms", float("nan")) / 2,
        "ik_ms_per_arm_p99": ik.get("p99_ms", float("nan")) / 2,
        "ik_solve_wall_ms_per_arm_p50": stages.get("ik_solve", {}).get("p50_ms", float("nan")) / 2,
        "ik_failures": loop.ik.failures,
    }


def _realtime(loop, seconds: float) -> dict[str, Any]:
    """Tick on the loop's own real-time thread; CPU of the whole process per wall second."""
    from smi_console.control.commands import Inject

    loop.submit(Inject(("left", "right"), "push", 1.0, seconds + 1.0))
    cpu0, wall0, sim0 = time.process_time(), time.perf_counter(), loop.scene.time
    loop.start()
    time.sleep(seconds)
    loop.stop()
    wall = time.perf_counter() - wall0
    return {
        "wall_s": wall,
        "real_time_factor": (loop.scene.time - sim0) / wall,
        "process_cpu_share_of_one_core": (time.process_time() - cpu0) / wall,
    }


def _latency(loop, touches: int) -> dict[str, Any]:
    from smi_console.control.commands import Inject, StopInject

    for side in loop.latencies:
        loop.latencies[side].clear()
    motions = ("torque-right", "push", "grab-forward", "touch-outside")
    for i in range(touches):
        loop.submit(Inject(("right",), motions[i % len(motions)], 1.0, 1.5))
        loop.run(1.5)
        loop.submit(StopInject())
        loop.run(0.6)
    lat = loop.latencies["right"]
    return {
        "touches": touches,
        "measured": len(lat),
        "median_ms": float(np.median(lat)) if lat else None,
        "max_ms": float(np.max(lat)) if lat else None,
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    from pathlib import Path

    import torch

    from smi_console.classifier.checkpoint import load_model
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.control.ik import IKConfig
    from smi_console.control.loop import LoopConfig, TeleopLoop
    from smi_console.sources.sim import SimSource, build_teleop_scene

    torch.set_num_threads(1)  # both variants on one thread: the loop is one thread
    seconds = 2.0 if args.quick else float(args.seconds)
    if args.model:
        model, info = load_model(args.model)
    else:
        model, info = _paper_model()
    task = getattr(args, "task", "none")
    out: dict[str, Any] = {
        "model": Path(args.model).name if args.model else "untrained paper-size",
        "task": task,
    }
    variants = {
        "optimised": (StreamingClassifier(model, info), IKConfig()),
        "naive": (TorchStepClassifier(model, info), IKConfig(rebuild_limits=True)),
    }
    for name, (clf, ik) in variants.items():
        scene = build_teleop_scene(task=task)
        source = SimSource(scene, seed=1)
        loop = TeleopLoop(scene, source, clf, LoopConfig(ik=ik, timing_clock="cpu"))
        out[name] = _session(loop, seconds)
        if name == "optimised":
            out["optimised_realtime"] = _realtime(loop, min(seconds, 4.0))
            scene = build_teleop_scene(task=task)
            source = SimSource(scene, seed=2)
            lat_clf = clf if args.model else OracleClassifier(source)
            loop = TeleopLoop(scene, source, lat_clf, LoopConfig())
            out["latency"] = {
                "classifier": "model" if args.model else "oracle (pipeline only)",
                **_latency(loop, 2 if args.quick else 6),
            }
    opt, naive = out["optimised"], out["naive"]
    lat = out["latency"]["median_ms"]
    out["targets"] = {
        "core_share_le_0.60": opt["core_share_for_real_time"] <= TARGET_CORE_SHARE,
        "ik_ms_per_arm_le_0.2": opt["ik_ms_per_arm_p50"] <= TARGET_IK_MS_PER_ARM,
        "latency_le_80ms": lat is not None and lat <= TARGET_LATENCY_MS,
        "speedup_vs_naive": naive["core_share_for_real_time"] / opt["core_share_for_real_time"],
    }
    return out
