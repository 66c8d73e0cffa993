"""The plot of a simulated loop: both accuracies against the number of recordings."""

from __future__ import annotations

from pathlib import Path

from smi_console.loop.simulate import LoopResult


def plot_loop(result: LoopResult, out: str | Path) -> Path:
    """Write a PNG: ACC after the action (solid) and eq. 11 (dashed) of the active model on
    the new operator's held-out set and on the original validation trajectories, per
    round, against the new operator's recordings; a kept-out candidate's ACC after the
    action as a hollow marker; the retrain times beside each point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rounds = result.rounds
    x = [r.recordings for r in rounds]
    fig, ax = plt.subplots(figsize=(7.0, 5.2), dpi=120)
    for name, part, colour in (
        ("new operator (held out)", "new_operator", "tab:red"),
        ("original validation", "original", "tab:blue"),
    ):
        after = [100 * getattr(r, part).acc_after_action for r in rounds]
        eq11 = [100 * getattr(r, part).acc for r in rounds]
        ax.plot(x, after, "o-", color=colour, label=f"{name}: ACC after the action")
        ax.plot(x, eq11, "s--", color=colour, alpha=0.6, label=f"{name}: eq. 11")
        kept = [r for r in rounds[1:] if not r.activated and getattr(r, f"candidate_{part}")]
        if kept:  # what a kept-out retrain read (the active model did not change)
            ax.plot([r.recordings for r in kept],
                    [100 * getattr(r, f"candidate_{part}").acc_after_action for r in kept],
                    "o", mfc="none", color=colour, label=f"{name}: kept-out candidate, after")  # fmt: skip
    base = rounds[0].original.acc_after_action * 100
    ax.axhspan(
        base - 2,
        base,
        color="tab:blue",
        alpha=0.08,
        label="target: in-distribution ACC after the action, less 2 points",
    )
    for r in rounds[1:]:
        note = f"r{r.round}: {r.retrain_s:.0f} s" + ("" if r.activated else " (kept out)")
        ax.annotate(note, (r.recordings, 100 * r.new_operator.acc_after_action),
                    textcoords="offset points", xytext=(4, -12), fontsize=7)  # fmt: skip
    ax.margins(x=0.15)  # room for the last round's note
    ax.set_xlabel("recordings of the new operator in the store")
    ax.set_ylabel("ACC (%)")
    ax.set_title(f"iterative loop, operator {result.config.get('operator')}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out
