"""Quick-update settings measured offline (docs/results/iterative-loop.md).

Trains warm starts of MODEL on STORE (a loop's grown store, read only) with each setting
``epochs:lr:replay`` (replay -1: every training trajectory), the way the console's quick
update trains (batch 32, the base model's roles), and scores each on the new operator's
held-out store and on the base model's original validation trajectories.

    .venv/bin/python scripts/quick_update_ablation.py --model smi_console/default_model \
        --store runs/loop/farid/data --original runs/data --test runs/test-farid \
        10:2e-4:200 20:5e-4:100 10:2e-4:e250 10:2e-4:400:0 10:2e-4:400:0.02:encoder+lstm

A setting is ``epochs:lr:replay[:gamma[:frozen]]``: ``replay`` -1 trains on every
training trajectory, ``eN`` draws N known ones afresh each epoch
(``TrainRequest.replay_each_epoch``); ``gamma`` the predictor term's weight (default
0.02); ``frozen`` the parts kept at the base's weights, joined by ``+``
(``TrainConfig.freeze``: encoder, lstm).

One JSON line per setting on stdout; the wall time is the training's, on ``--threads``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import asdict
from pathlib import Path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", type=Path, required=True)
    p.add_argument("--store", type=Path, required=True, help="the grown store to train on")
    p.add_argument("--original", type=Path, required=True, help="the store MODEL trained on")
    p.add_argument("--test", type=Path, required=True, help="the new operator's held-out store")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("settings", nargs="+", help="epochs:lr:replay")
    args = p.parse_args()

    from smi_console.classifier.pipeline import TrainRequest, train_model
    from smi_console.classifier.train import TrainConfig
    from smi_console.loop.simulate import original_validation, score

    original = original_validation(args.model, args.original)
    base = {
        "test": score(args.model, args.test),
        "original": score(args.model, args.original, original),
    }
    print(json.dumps({"setting": "base", **{k: asdict(v) for k, v in base.items()}}), flush=True)
    for setting in args.settings:
        parts = setting.split(":")
        epochs, lr, replay = parts[:3]
        each = replay.startswith("e")
        replay = replay.lstrip("e")
        gamma = float(parts[3]) if len(parts) > 3 else 0.02
        freeze = tuple(parts[4].split("+")) if len(parts) > 4 and parts[4] else ()
        cfg = TrainConfig(
            freeze=freeze,
            gamma=gamma,
            epochs=int(epochs),
            lr=float(lr),
            batch_size=32,
            seed=args.seed,
            threads=args.threads,
            progress=False,
            validate_every=int(epochs),  # as the console's quick update: once, at the end
        )
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "model"
            request = TrainRequest(
                data=args.store,
                config=cfg,
                out=out,
                init=args.model,
                replay=None if int(replay) < 0 else int(replay),
                replay_each_epoch=each,
            )
            t0 = time.perf_counter()
            outcome = train_model(request)
            seconds = time.perf_counter() - t0
            test = score(out, args.test)
            orig = score(out, args.original, original)
        c = outcome.comparison
        line = {
            "setting": setting,
            "seconds": round(seconds, 1),
            "train": None if outcome.replay is None else len(outcome.replay.ids),
            "test": asdict(test),
            "original": asdict(orig),
            "better": None if c is None else c.better,
            "fresh_after": None
            if c is None or c.fresh is None
            else [c.fresh[0].acc_after_action, c.fresh[1].acc_after_action],
            "known_acc": None if c is None or c.known is None else [c.known[0].acc, c.known[1].acc],
        }
        print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
