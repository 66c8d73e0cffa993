"""``smi-console bench CONCERN``: one benchmark per concern, each beside its baseline.

A concern is a module ``smi_console.bench.<concern>`` (a ``-`` in the concern is ``_`` in
the module's name) with ``add_arguments(parser)`` and ``run(args) -> dict``; the dict is
printed as a table (or JSON with ``--json``).
"""

from __future__ import annotations

import argparse
import importlib
import json

from smi_console.errors import UnknownNameError

CONCERNS: dict[str, str] = {
    "sim": "physics steps/s and trajectory time, contact readout vs MuJoCo touch sensors",
    "generate": "dataset generation throughput vs a one-process touch-sensor baseline",
    "inference": "streaming classifier latency per tick vs eager nn.LSTM",
    "train": "seconds per epoch vs a plain fp32 Adam loop",
    "loop": "the live loop's CPU per stage vs a naive loop",
    "console": "server CPU of the visual updates with browser clients connected; "
    "--minutes M: a soak (RSS, real-time factor, dropped frames)",
    "kills": "kill -9 during generate, a console record and a retrain; nothing lost",
    "source": "the live loop on the UDP source: a clean stream vs loss and jitter, and the "
    "stop time after the driver is killed",
    "self-motion": "spurious commands per minute on untouched patches while the robot moves "
    "on a script, beside the robot standing still",
}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("bench", help="run a benchmark beside its baseline")
    bsub = p.add_subparsers(dest="concern", metavar="CONCERN", required=True)
    for name, text in CONCERNS.items():
        bp = bsub.add_parser(name, help=text)
        bp.add_argument("--json", action="store_true", help="print the result as JSON")
        bp.add_argument(
            "--quick", action="store_true", help="a short run (seconds) to check the plumbing"
        )
        try:
            mod = importlib.import_module(_module(name))
        except ModuleNotFoundError as exc:
            if exc.name != _module(name):
                raise
            bp.set_defaults(_bench=None)
            continue
        if hasattr(mod, "add_arguments"):
            mod.add_arguments(bp)
        bp.set_defaults(_bench=mod)
    return p


def _print_table(result: dict, indent: str = "") -> None:
    for key, value in result.items():
        if isinstance(value, dict):
            print(f"{indent}{key}:")
            _print_table(value, indent + "  ")
        elif isinstance(value, float):
            print(f"{indent}{key:<40} {value:.4g}")
        else:
            print(f"{indent}{key:<40} {value}")


def run(args: argparse.Namespace) -> int:
    mod = args._bench
    if mod is None:
        raise UnknownNameError(
            "benchmark (not implemented yet)",
            args.concern,
            [c for c in CONCERNS if _available(c)],
        )
    result = mod.run(args)
    if args.json:
        print(json.dumps(result, indent=2, default=float))
    else:
        _print_table(result)
    return 0


def _module(name: str) -> str:
    return f"smi_console.bench.{name.replace('-', '_')}"


def _available(name: str) -> bool:
    try:
        importlib.import_module(_module(name))
    except ModuleNotFoundError:
        return False
    return True
