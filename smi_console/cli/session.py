"""``smi-console session export``: a store's trajectories as a ROS 2 bag or a Foxglove MCAP."""

from __future__ import annotations

import argparse

from smi_console.errors import ConfigError, StoreError

# --format: what it writes
_FORMATS = {
    "rosbag2": "a rosbag2 folder with sqlite3 storage (.db3)",
    "mcap": "a rosbag2 folder with MCAP storage (.mcap)",
    "foxglove": "one plain .mcap file Foxglove plots without setup (JSON, foxglove.Log)",
}


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("session", help="export sessions for ROS 2 and Foxglove (rosbag2, MCAP)")
    asub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    ex = asub.add_parser(
        "export",
        help="write trajectories to a ROS 2 bag or a Foxglove MCAP (docs/ros.md)",
        description="Write trajectories one after another at 100 Hz, with a label at the "
        "start and end of each. Formats: " + "; ".join(f"{k}: {v}" for k, v in _FORMATS.items()),
    )
    ex.add_argument("dir", help="store directory")
    ex.add_argument("--format", required=True, choices=tuple(_FORMATS), help="what to write")
    ex.add_argument(
        "--out", required=True, help="bag folder (rosbag2, mcap) or .mcap file (foxglove) to create"
    )
    ex.add_argument("--ids", default=None, help="comma-separated trajectory ids (default: all)")
    ex.add_argument("--limit", type=int, default=None, help="at most the first N of them")
    ex.add_argument(
        "--model",
        default=None,
        help="foxglove: also play the trajectories through the live loop with this model "
        "and write its class probabilities and commands per tick (about 4 ms a tick here)",
    )
    ex.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from smi_console.data.store import Store

    if Path(args.out).resolve().is_relative_to(Path(args.dir).resolve()):
        raise ConfigError(f"--out {args.out} lies inside the store {args.dir}: write it elsewhere")
    ids = _parse_ids(args.ids)
    if args.limit is not None and args.limit < 1:
        raise ConfigError(f"--limit must be a positive number of trajectories, got {args.limit}")
    with Store.open(args.dir, readonly=True) as store:
        chosen = [r.id for r in store.records()] if ids is None else ids
        for tid in chosen:
            store.record(tid)  # unknown ids fail here, listing the valid ones
        chosen = chosen[: args.limit]
        if not chosen:
            raise StoreError(f"nothing to export: {args.dir} has no trajectories")
        items = store.iter_trajectories(chosen)
        progress = not args.no_progress
        if args.model is not None and args.format != "foxglove":
            raise ConfigError("--model needs --format foxglove (bags carry the skin and labels)")
        if args.format == "foxglove":
            from smi_console.data.bag_foxglove import write_mcap_foxglove

            extra: dict = {}
            if args.model is not None:
                from smi_console.control.session import replay_ticks
                from smi_console.data.bag_layout import TICK_NS

                trajs = list(items)
                start = max(0, int(trajs[0].record.meta.created * 1e9) // TICK_NS * TICK_NS)
                ticks, classes = replay_ticks(trajs, args.model, start_ns=start)
                extra = {"loop": ticks, "classes": classes, "start_ns": start}
                items = iter(trajs)
            s = write_mcap_foxglove(items, args.out, total=len(chosen), progress=progress, **extra)
        else:
            from smi_console.data.bag_write import write_bag

            storage = "sqlite3" if args.format == "rosbag2" else "mcap"
            s = write_bag(items, args.out, storage=storage, total=len(chosen), progress=progress)
    print(
        f"wrote {s.n_trajectories} trajectories ({s.n_frames} frames) to {s.path} "
        f"({s.n_bytes / 1e6:.1f} MB, {args.format})"
    )
    return 0


def _parse_ids(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        ids = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ConfigError(
            f"--ids takes comma-separated integers, e.g. 1,2,3; got {text!r}"
        ) from None
    if not ids:
        raise ConfigError("--ids is empty: give comma-separated ids, e.g. 1,2,3")
    return ids
