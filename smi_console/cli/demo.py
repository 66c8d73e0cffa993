"""``smi-console demo coffee|box|cart``: the paper's demonstrations by a simulated operator."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass

TASKS = ("coffee", "box", "cart")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "demo",
        help="run a demonstration task through the skin loop with a simulated operator",
        description=(
            "A simulated operator performs the task (make coffee, move box, push cart) only "
            "by contact motions on the simulated patches: hand -> physics -> skin -> "
            "classifier -> mapping -> IK, grippers, wheels. Per seed: success, time, motions, "
            "misclassified commands, safety stops and how often the operator took hold "
            "again (redos); then the success rate with its 95 %% "
            "interval (docs/demos.md)."
        ),
    )
    p.add_argument("task", choices=TASKS)
    p.add_argument("--seeds", type=int, default=1, help="number of seeds (default 1)")
    p.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    p.add_argument(
        "--model",
        default="default",
        help="classifier folder, 'default' (shipped) or 'oracle' (a perfect classifier)",
    )
    p.add_argument("--operator", default="alice", help="hand profile (default alice)")
    p.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    p.add_argument("--jobs", type=int, default=1, help="seeds run in parallel processes")
    p.add_argument(
        "--base",
        choices=("lock", "free"),
        default="lock",
        help="lock: the operator locks the base for every step that does not move it "
        "(default); free: the base stays free throughout",
    )
    p.add_argument("--json", action="store_true", help="print the runs and the summary as JSON")
    p.add_argument("--record", help="save each run as an episode in this folder")
    p.add_argument("--plot", help="draw the paper's Fig. 8 of the first seed to this PNG")
    return p


@dataclass(frozen=True)
class _Job:
    """One seed to run (picklable, for the worker processes)."""

    task: str
    seed: int
    model: str
    operator: str
    support: str
    record: str | None
    keep: bool  # return the result too (the first seed, to plot)
    base_lock: bool = True


def _one(job: _Job) -> tuple[dict, object | None]:
    """One seed, in this process or a worker (returns the summary, and the result if the
    first seed is to be plotted)."""
    from smi_console.demos.operator import OperatorConfig
    from smi_console.demos.runner import DemoConfig, load_classifier, run_demo
    from smi_console.demos.tasks import get_task

    task = get_task(job.task)
    clf, name = load_classifier(job.model)
    config = DemoConfig(
        seed=job.seed,
        support=job.support,
        operator=OperatorConfig(profile=job.operator),
        base_lock=job.base_lock,
    )
    recorder = None
    if job.record:
        from pathlib import Path

        from smi_console.demos.episodes import EpisodeRecorder

        recorder = EpisodeRecorder(Path(job.record), task, config, name)
    result = run_demo(task, config, clf, name, on_tick=recorder)
    if recorder is not None:
        recorder.finish(result)
    return result.summary(), (result if job.keep else None)


def run(args: argparse.Namespace) -> int:
    from smi_console.demos.report import aggregate, format_table
    from smi_console.errors import ConfigError
    from smi_console.sim.operators import get_operator

    if args.seeds < 1 or args.jobs < 1:
        raise ConfigError("--seeds and --jobs must be at least 1")
    get_operator(args.operator)
    jobs = [
        _Job(args.task, args.first_seed + i, args.model, args.operator, args.support,
             args.record, i == 0 and bool(args.plot), args.base == "lock")
        for i in range(args.seeds)
    ]  # fmt: skip
    runs, first = [], None

    def progress(summary: dict) -> None:  # on stderr, so --json stays one document
        print(f"[{len(runs)}/{len(jobs)}] seed {summary['seed']}: "
              f"{'success' if summary['success'] else 'failed'} in {summary['time_s']} s"
              + (f" ({summary['failure']})" if summary["failure"] else ""),
              file=sys.stderr, flush=True)  # fmt: skip

    if args.jobs == 1 or args.record:  # episodes are numbered by one writer at a time
        for job in jobs:
            summary, result = _one(job)
            runs.append(summary)
            first = first or result
            progress(summary)
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(args.jobs, mp_context=mp.get_context("spawn")) as pool:
            for summary, result in pool.map(_one, jobs):
                runs.append(summary)
                first = first or result
                progress(summary)
    total = aggregate(runs)
    if args.plot and first is not None:
        from smi_console.demos.plot import plot_run

        plot_run(first, args.plot)  # type: ignore[arg-type]
    if args.json:
        print(json.dumps({"runs": runs, "summary": total}, indent=1))
    else:
        print(format_table(runs, total))
        if args.plot:
            print(f"plot: {args.plot}")
    return 0
