"""``smi-console generate``: simulate a labelled dataset into a store."""

from __future__ import annotations

import argparse
import os

from smi_console.errors import ConfigError


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "generate",
        help="simulate operators performing the 17 contact motions into a dataset store",
        description=(
            "Simulate labelled trajectories (375 frames at 100 Hz) on both patch geometries, "
            "each starting mid-way through another motion (the paper's tricks 1 and 2). "
            "Default: the paper's scale, 1038 trajectories balanced over the 17 classes, elastomer."
        ),
    )
    p.add_argument("--out", required=True, help="dataset directory (created, or appended to)")
    p.add_argument(
        "--per-class",
        type=int,
        default=None,
        help="trajectories per class (default: the paper scale, 1038 over the 17 classes; 61 per class for a subset)",
    )
    p.add_argument("--classes", default=None, help="comma-separated class slugs (default: all 17)")
    p.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    p.add_argument(
        "--operators",
        "--operator",
        dest="operators",
        default=None,
        metavar="NAME|PATH.toml[,...]",
        help="comma-separated operator profiles: built-in names (alice, bruno, chen, dana) "
        "or operator files (docs/operators.md); default: the four built-in ones",
    )
    p.add_argument(
        "--prior-probability",
        type=float,
        default=1.0,
        help="share of trajectories that start mid-way through another motion (trick 2; "
        "default 1, as the paper); the others start from rest, the hand away",
    )
    p.add_argument(
        "--prior-seconds",
        default=None,
        metavar="MIN-MAX",
        help="how long the prior motion runs before the operator changes to the target, "
        "drawn uniformly in MIN-MAX seconds for every operator (default: each operator's "
        "own onset, 0-0.2 s, the paper's protocol; e.g. 0.2-1.5 for the earlier long prior)",
    )
    p.add_argument("--seed", type=int, default=0, help="master seed (same seed, same data)")
    p.add_argument(
        "--workers", type=int, default=min(2, os.cpu_count() or 1), help="worker processes"
    )
    p.add_argument(
        "--batch",
        type=int,
        default=16,
        help="trajectories committed together (an interrupted run keeps every whole batch)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.classes import parse_classes
    from smi_console.data.generate import GenerateConfig, generate_dataset, parse_seconds_range
    from smi_console.sim.operators import parse_operators

    config = GenerateConfig(
        per_class=args.per_class,
        classes=parse_classes(args.classes),
        support=args.support,
        operators=parse_operators(args.operators),
        seed=args.seed,
        workers=args.workers,
        prior_probability=args.prior_probability,
        prior_seconds=parse_seconds_range(args.prior_seconds),
    )
    if args.batch < 1:
        raise ConfigError(f"--batch must be at least 1, got {args.batch}")
    summary = generate_dataset(config, args.out, batch=args.batch, progress=not args.no_progress)
    print(f"wrote {summary} to {args.out}")
    return 0
