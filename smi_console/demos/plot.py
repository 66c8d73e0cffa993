"""The paper's Fig. 8 for one run: arm states, both sides' pose commands, gripper gaps and
wheel commands over time, the task's steps shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .runner import DemoResult

POSE = ("vx", "vy", "vz", "wx", "wy", "wz")


def plot_run(result: DemoResult, out: str | Path) -> Path:
    """Draw ``result`` to ``out`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = result.trace
    t = np.asarray(tr.t)
    ee = np.asarray(tr.ee)  # (n, 2, 3)
    cmd = np.asarray(tr.commands)  # (n, 2, 8)
    grip = np.asarray(tr.gripper)
    wheel = np.asarray(tr.wheel)
    steps = np.asarray(tr.step)
    fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    title = f"{result.task}, seed {result.seed}, {result.model or 'oracle'}: "
    title += f"{'success' if result.success else 'failed'} in {result.time_s:.1f} s"
    axes[0].set_title(title)
    for k, side in enumerate(("left", "right")):
        for j, (axis, ls) in enumerate(zip("xyz", ("-", "--", ":"), strict=True)):
            axes[0].plot(t, ee[:, k, j], ls, color=f"C{k}", label=f"{side} {axis}")
    axes[0].set_ylabel("end effector (m)")
    axes[0].legend(ncol=6, fontsize=7)
    for k, side in enumerate(("left", "right")):
        ax = axes[1 + k]
        for j, name in enumerate(POSE):
            ax.plot(t, cmd[:, k, j], label=name)
        ax.set_ylabel(f"{side} pose cmd\n(m/s, rad/s)")
        ax.legend(ncol=6, fontsize=7)
    for k, side in enumerate(("left", "right")):
        axes[3].plot(t, 1000 * grip[:, k], color=f"C{k}", label=side)
        axes[4].plot(t, wheel[:, k], color=f"C{k}", label=side)
    axes[3].set_ylabel("gripper gap (mm)")
    axes[3].legend(fontsize=7)
    axes[4].set_ylabel("wheel cmd (rad/s)")
    axes[4].set_xlabel("time (s)")
    axes[4].legend(fontsize=7)
    if len(steps):  # shade every other step, name each at the top
        edges = np.flatnonzero(np.diff(steps)) + 1
        starts = np.r_[0, edges]
        ends = np.r_[edges, len(steps) - 1]
        for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
            for ax in axes:
                if i % 2:
                    ax.axvspan(t[a], t[b], color="0.92", zorder=0)
            k = int(steps[a])
            if k < len(result.steps):
                axes[0].text(t[a], 1.0, str(k + 1), transform=axes[0].get_xaxis_transform(),
                             fontsize=7, va="bottom")  # fmt: skip
    fig.text(0.01, 0.005, "steps: " + "; ".join(f"{i + 1} {s}" for i, s in enumerate(result.steps)),
             fontsize=6, wrap=True)  # fmt: skip
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
