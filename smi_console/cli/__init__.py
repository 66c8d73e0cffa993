"""The ``smi-console`` entry point: parse arguments, then call into the packages.

Each subcommand lives in its own module of this package, exposing ``add_parser`` and
``run``; modules import heavy dependencies (torch, mujoco, viser) only inside ``run``,
so ``smi-console --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from smi_console import __version__
from smi_console.errors import SmiError

# (subcommand, module in smi_console.cli)
_COMMANDS: tuple[tuple[str, str], ...] = (
    ("generate", "generate"),
    ("dataset", "dataset"),
    ("session", "session"),
    ("episodes", "episodes"),
    ("train", "train"),
    ("evaluate", "evaluate"),
    ("teleop", "teleop"),
    ("demo", "demo"),
    ("serve", "serve"),
    ("skin", "skin"),
    ("skin-send", "skin_send"),
    ("loop", "loop"),
    ("experiment", "experiment"),
    ("bench", "bench"),
)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (used by ``main`` and by the docs)."""
    parser = argparse.ArgumentParser(
        prog="smi-console",
        description="SMI Console: skin-machine interface simulation, data, training and teleoperation.",
    )
    parser.add_argument("--version", action="version", version=f"smi-console {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _COMMANDS:
        try:
            mod = importlib.import_module(f"smi_console.cli.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"smi_console.cli.{module}":
                raise
            continue  # not built yet
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``smi-console``; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0 if args.command is None else 2
    try:
        code = args._run(args)
    except SmiError as exc:
        print(f"smi-console {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the command cannot read or write: one line, no traceback
        where = f" {exc.filename}" if exc.filename else ""
        print(
            f"smi-console {args.command}: error:{where}: {exc.strerror or exc} "
            "(check that the path exists and is writable)",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
