"""Figures that need the simulator rather than training runs (paper Fig. 6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smi_console.skin.frame import modality_columns


def support_traces(
    out_png: Path, *, motion: str = "torque-left", operator: str = "alice", seed: int = 0
) -> Path:
    """Accelerometer and force traces of the same sideways motion on both supports.

    The same operator performs ``motion`` (a Torque motion: palm pressed, then a sideways
    moment) on the right patch mounted on the elastomer and on the PLA support, with the
    same trial parameters and noise seed. Accelerations are shown in g (mean over the
    cells that carry load), the normal force as the sum over all force points.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from smi_console.sim.operators import get_operator
    from smi_console.sim.performer import Performer, Schedule, performer_scene
    from smi_console.sim.scene import SceneConfig
    from smi_console.skin.firmware import FirmwareConfig

    fw = FirmwareConfig()
    traces = {}
    for support in ("elastomer", "pla"):
        op = get_operator(operator)
        scene = performer_scene(
            SceneConfig(kind="bench", support=support, side="right"),  # type: ignore[arg-type]
            op.hand,
        )
        performer = Performer(scene, "right")
        params = op.draw(np.random.default_rng(seed))
        scene.reset(seed=seed)
        frames = performer.perform(Schedule(motion, params), np.random.default_rng(seed))
        force = frames[:, modality_columns("force")].reshape(len(frames), -1, 3)
        loaded = force.sum(axis=(0, 2)) > 0.05 * force.sum(axis=(0, 2)).max()
        acc = frames[:, modality_columns("acceleration")].reshape(len(frames), -1, 3)
        acc_g = (acc[:, loaded, :] - 0.5) * 2 * fw.accel_range_g
        traces[support] = (force.sum(axis=(1, 2)) * fw.force_range_n, acc_g.mean(axis=1))
    t = np.arange(len(frames)) / 100.0
    fig, axes = plt.subplots(4, 1, figsize=(7, 7), sharex=True, dpi=120)
    for support, (f, a) in traces.items():
        style = "-" if support == "elastomer" else "--"
        axes[0].plot(t, f, style, label=support)
        for k, name in enumerate("xyz"):
            axes[k + 1].plot(t, a[:, k] - a[:40, k].mean(), style, label=support)
            axes[k + 1].set_ylabel(f"a_{name} - rest (g)")
    axes[0].set_ylabel("sum of normal forces (N)")
    axes[0].set_title(f"{motion} on elastomer vs PLA support (cf. paper Fig. 6)")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png)
    plt.close(fig)
    return out_png
