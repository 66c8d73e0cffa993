"""``smi-console experiment NAME``: the paper's investigations, one command each."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

EXPERIMENT_NAMES = ("modality", "support", "regularizer", "operators")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "experiment",
        help="reproduce a paper investigation (modality, support, regularizer, operators)",
        description="Generate the data, train every (condition, seed) job, and write "
        "curves.json, figures and summary.md. Rerunning skips finished jobs.",
    )
    p.add_argument("name", choices=EXPERIMENT_NAMES)
    p.add_argument(
        "--preset",
        default="local",
        choices=("paper", "local", "quick"),
        help="scale: paper (9 seeds x 200 epochs), local (3 seeds, fewer epochs; default), "
        "quick (plumbing check, seconds)",
    )
    p.add_argument("--seeds", type=int, help="override the preset's number of seeds")
    p.add_argument("--epochs", type=int, help="override the preset's epochs per run")
    p.add_argument("--out", type=Path, help="output folder (default runs/experiments/NAME-PRESET)")
    p.add_argument("--data", type=Path, help="use this 17-class store instead of generating one")
    p.add_argument("--workers", type=int, default=1, help="jobs running at once (local backend)")
    p.add_argument("--threads", type=int, default=2, help="torch threads per job")
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run jobs as Ray tasks: 'local' starts a Ray instance, or a cluster address",
    )
    p.add_argument("--json", action="store_true", help="print the final table as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.experiments.experiment import run_experiment
    from smi_console.experiments.presets import get_preset
    from smi_console.experiments.report import condition_table
    from smi_console.experiments.runner import RunnerConfig

    preset = get_preset(args.preset)
    out = args.out or Path("runs") / "experiments" / f"{args.name}-{args.preset}"
    runner = RunnerConfig(
        backend="ray" if args.ray else "local",
        workers=args.workers,
        threads_per_job=args.threads,
        ray_address=args.ray or "local",
        progress=not args.json,
    )
    outcome = run_experiment(
        args.name,
        preset,
        out,
        runner=runner,
        seeds=args.seeds,
        epochs=args.epochs,
        data_dir=args.data,
    )
    rows = condition_table(outcome.results)
    if args.json:
        print(json.dumps({"out": str(outcome.out_dir), "rows": rows}, indent=2))
    else:
        print(outcome.summary.read_text())
        print(f"written: {outcome.summary}, {', '.join(str(f) for f in outcome.figures)}")
    return 0
