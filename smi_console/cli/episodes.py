"""``smi-console episodes info|export DIR``: recorded demonstrations, listed or exported."""

from __future__ import annotations

import argparse
import json

from smi_console.errors import ConfigError

_FORMATS = {"lerobot": "a LeRobot v3 dataset folder (lerobot 0.4; docs/episodes.md)"}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "episodes", help="list recorded demonstration episodes or export them (LeRobot)"
    )
    asub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    info = asub.add_parser(
        "info",
        help="one line per episode: task, seed, success, frames, duration",
        description="List the finished episodes of an episodes folder (docs/episodes.md).",
    )
    info.add_argument("dir", help="episodes folder")
    info.add_argument("--json", action="store_true", help="print the summaries as JSON")
    ex = asub.add_parser(
        "export",
        help="write the episodes as a dataset for imitation learning (LeRobot v3)",
        description="Write every finished episode of DIR to a new dataset folder OUT; DIR is "
        "only read. Formats: " + "; ".join(f"{k}: {v}" for k, v in _FORMATS.items()),
    )
    ex.add_argument("dir", help="episodes folder")
    ex.add_argument("--format", required=True, choices=tuple(_FORMATS), help="what to write")
    ex.add_argument("--out", required=True, help="dataset folder to create")
    ex.add_argument(
        "--fps",
        type=float,
        default=None,
        help="frame rate of the dataset: the episodes' rate divided by a whole number "
        "(100 Hz episodes: 50, 25, 20, 10, ...); default: the episodes' rate",
    )
    ex.add_argument(
        "--repo-id",
        default="local/smi-episodes",
        help="dataset name for LeRobotDataset(repo_id, root=OUT) and the dataset card",
    )
    ex.add_argument(
        "--task",
        action="append",
        default=[],
        metavar="NAME=TEXT",
        help="task string of episodes named NAME (default: coffee='make coffee', "
        "box='move box', cart='push cart', others their name); repeatable",
    )
    ex.add_argument(
        "--no-probs",
        action="store_true",
        help="leave observation.probs out (by default it is in when every episode has them)",
    )
    ex.add_argument("--force", action="store_true", help="replace OUT if it is an earlier export")
    return p


def run(args: argparse.Namespace) -> int:
    if args.action == "info":
        return _info(args)
    from smi_console.episodes.lerobot import export_lerobot

    tasks = {}
    for item in args.task:
        name, sep, text = item.partition("=")
        if not sep or not name or not text:
            raise ConfigError(f"--task {item!r}: give NAME=TEXT, e.g. coffee='make coffee'")
        tasks[name] = text
    report = export_lerobot(
        args.dir,
        args.out,
        fps=args.fps,
        repo_id=args.repo_id,
        tasks=tasks,
        probs=False if args.no_probs else None,
        force=args.force,
    )
    print(
        f"wrote {report.out}: {report.episodes} episodes, {report.frames} frames at "
        f"{report.fps} Hz (1 tick in {report.stride}), {report.data_files} data file(s)"
    )
    print(f"tasks: {', '.join(report.tasks)}")
    print(f"features: {', '.join(report.features)}")
    for note in report.notes:
        print(f"note: {note}")
    return 0


def _info(args: argparse.Namespace) -> int:
    from pathlib import Path

    from smi_console.episodes.format import TMP_PREFIX
    from smi_console.episodes.read import summaries

    heads = summaries(args.dir)
    if args.json:
        rows = [
            {
                "folder": h.path.name,
                "index": h.index,
                **h.meta.to_json(),
                "success": h.success,
                "frames": h.frames,
                "duration_s": h.duration_s,
                "steps": list(h.steps),
                "info": h.info,
            }
            for h in heads
        ]
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'episode':>7}  {'task':<12} {'seed':>6}  {'success':<7} {'frames':>7} {'duration':>9}")
    for h in heads:
        print(
            f"{h.index:>7}  {h.meta.task:<12} {h.meta.seed:>6}  {'yes' if h.success else 'no':<7}"
            f" {h.frames:>7} {h.duration_s:>8.2f}s"
        )
    ok = sum(h.success for h in heads)
    seconds = sum(h.duration_s for h in heads)
    print(f"{len(heads)} episodes, {ok} successful, {seconds:.1f} s in all")
    stale = [p.name for p in Path(args.dir).iterdir() if p.name.startswith(TMP_PREFIX)]
    if stale:
        print(
            f"{len(stale)} unfinished folder(s) left by an interrupted write ({', '.join(stale)}): "
            "not episodes, safe to delete"
        )
    return 0
