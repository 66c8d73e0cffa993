"""``smi-console loop simulate``: the iterative collection loop, run through the console's
API as a person would, measured per round (docs/results/iterative-loop.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("loop", help="the iterative collection loop (trick 3), simulated")
    asub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    s = asub.add_parser(
        "simulate",
        help="a new operator brought in: use, correct, record, retrain, per round",
        description="Start a console on a copy of DATA (DATA is only read) with the model M "
        "active and OPERATOR as the simulated operator; per round, perform the 17 motions "
        "live, save the misrecognised ones with 'that was wrong', top up to K recordings, "
        "retrain (a quick update), activate if better, and measure the active model on a "
        "held-out set of the operator and on the original validation trajectories.",
    )
    s.add_argument("--model", required=True, type=Path, help="model folder to start from")
    s.add_argument("--data", required=True, type=Path, help="the store it was trained on")
    s.add_argument("--operator", required=True, metavar="NAME|PATH.toml", help="the new operator")
    s.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    s.add_argument("--per-round", type=int, default=17, help="recordings per round (K)")
    s.add_argument("--test-per-class", type=int, default=4, help="held-out trajectories per class")
    s.add_argument(
        "--epochs", type=int, default=None, help="epochs of each retrain (default: the console's)"
    )
    s.add_argument(
        "--replay",
        type=int,
        default=None,
        help="known trajectories each quick update replays (default: the console's); "
        "-1: a full fine-tune on every trajectory",
    )
    s.add_argument(
        "--replay-once",
        action="store_true",
        help="draw the replay once for the whole update (default: afresh each epoch, the "
        "console's)",
    )
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    s.add_argument("--work", type=Path, default=None, help="keep the copy and models here")
    s.add_argument("--test-data", type=Path, default=None, help="a held-out store to reuse")
    s.add_argument("--json", action="store_true", help="print the rounds as JSON")
    s.add_argument("--plot", type=Path, default=None, help="write the accuracies as a PNG")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.loop.simulate import QUICK_REPLAY, LoopConfig, simulate_loop

    replay = QUICK_REPLAY if args.replay is None else (None if args.replay < 0 else args.replay)
    cfg = LoopConfig(
        model=args.model,
        data=args.data,
        operator=args.operator,
        rounds=args.rounds,
        per_round=args.per_round,
        test_per_class=args.test_per_class,
        seed=args.seed,
        epochs=args.epochs,
        replay=replay,
        replay_each_epoch=not args.replay_once,
        support=args.support,
        work=args.work,
        test_data=args.test_data,
    )
    say = (lambda line: print(line, file=sys.stderr)) if args.json else print
    result = simulate_loop(cfg, say=say)
    if args.plot is not None:
        from smi_console.loop.plot import plot_loop

        say(f"plot: {plot_loop(result, args.plot)}")
    if args.json:
        print(json.dumps(result.to_dict(), indent=1))
    return 0
