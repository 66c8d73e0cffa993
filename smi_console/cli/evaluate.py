"""``smi-console evaluate``: metrics of a trained model on a store's validation split."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "evaluate",
        help="ACC (eq. 11), per-class ACC, confusion matrix and reaction time of a model",
        description="Evaluate a model directory on a store. By default on the validation "
        "split the model was trained with (same seed and fraction).",
    )
    p.add_argument("--model", required=True, help="model directory")
    p.add_argument("--data", required=True, help="dataset store directory")
    p.add_argument(
        "--split",
        choices=("val", "all", "train"),
        default="val",
        help="which trajectories (default: the model's validation split)",
    )
    p.add_argument(
        "--out", default=None, help="where to write metrics/confusion (default MODEL/evaluation)"
    )
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.classifier.checkpoint import load_model
    from smi_console.classifier.evaluate import evaluate_model
    from smi_console.classifier.store_io import load_split, write_evaluation
    from smi_console.classifier.trainer import load_sequences_for
    from smi_console.data.store import Store

    model, info = load_model(args.model)
    seed = int(info.train.get("seed", 0))
    fraction = float(info.train.get("val_fraction", 0.2))
    with Store.open(args.data, readonly=True) as store:
        data = load_split(store, info.classes, seed=seed, val_fraction=fraction, part=args.split)
    seqs = load_sequences_for(info, data.x, data.y)
    metrics = evaluate_model(model, seqs, info.classes, data.onsets)
    out = Path(args.out) if args.out else Path(args.model) / "evaluation"
    paths = write_evaluation(out, metrics)
    if args.json:
        print(
            json.dumps(
                {**metrics.to_dict(), "data_hash": data.data_hash, "split": args.split}, indent=2
            )
        )
        return 0
    print(f"{args.split} split: {metrics.n_trajectories} trajectories, {metrics.n_steps} steps")
    print(f"ACC (eq. 11)        {metrics.acc:.4f}")
    print(f"ACC at last step    {metrics.acc_last:.4f}")
    if metrics.reaction_median is not None:
        print(
            f"reaction (steps)    median {metrics.reaction_median:.0f}, "
            f"p90 {metrics.reaction_p90:.0f} ({metrics.settled}/{metrics.with_onset} settle)"
        )
    for slug, acc in metrics.per_class_acc.items():
        print(f"  {slug:<18} {acc:.4f}")
    print(f"confusion matrix: {paths['confusion_png']}")
    return 0
