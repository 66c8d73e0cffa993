"""``smi-console dataset ACTION``: inspect, check, plot, edit, export and import a store."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from smi_console.errors import StoreError

if TYPE_CHECKING:
    from smi_console.data.store import Store

_ACTIONS = (
    ("info", "counts per class, patch, operator, support, source; shape; value ranges"),
    ("list", "one line per trajectory (filters optional)"),
    ("check", "verify integrity (every row's signals and hashes, no orphans, schema)"),
    ("plot", "one representative trajectory per class as a heatmap strip"),
    (
        "separability",
        "how well a window of each trajectory separates the classes (a ridge check, not ours)",
    ),
    ("export", "write the whole dataset to one portable .npz file"),
    ("import", "create a store from an exported .npz file"),
    ("import-bag", "add the labelled trajectories of a ROS 2 bag to a store (docs/ros.md)"),
    ("relabel", "give a trajectory another class (undoable)"),
    ("tag", "add tags to a trajectory (undoable)"),
    ("untag", "remove tags from a trajectory (undoable)"),
    ("delete", "soft-delete a trajectory (undoable)"),
    ("restore", "bring back a soft-deleted trajectory (undoable)"),
    ("undo", "undo the last relabel/tag/untag/delete/restore (repeatable)"),
)


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("dataset", help="inspect, check, edit, export and import a dataset store")
    asub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    parsers = {name: asub.add_parser(name, help=text) for name, text in _ACTIONS}
    for name, ap in parsers.items():
        if name == "import":
            ap.add_argument("file", help="an .npz written by `dataset export`")
            ap.add_argument("--out", required=True, help="new store directory")
            ap.add_argument(
                "--mark-imported", action="store_true", help="set every source to 'imported'"
            )
            continue
        if name == "import-bag":
            ap.add_argument("bag", help="a rosbag2 folder, .db3 or .mcap with smi_msgs topics")
            ap.add_argument("--into", required=True, help="store directory (created if none)")
            ap.add_argument(
                "--label-topic", default=None, help="the SkinLabel topic (default /smi/label)"
            )
            ap.add_argument(
                "--mark-imported", action="store_true", help="set every source to 'imported'"
            )
            ap.add_argument("--no-progress", action="store_true", help="no progress bar")
            continue
        ap.add_argument("dir", help="store directory")
        if name in ("relabel", "tag", "untag", "delete", "restore"):
            ap.add_argument("id", type=int, help="trajectory id")
    parsers["info"].add_argument("--json", action="store_true", help="print JSON")
    parsers["info"].add_argument(
        "--no-ranges", action="store_true", help="skip value ranges (does not read signals)"
    )
    for flag in ("--label", "--side", "--operator", "--support", "--source", "--tag"):
        parsers["list"].add_argument(flag, default=None, help=f"only this {flag[2:]}")
    parsers["list"].add_argument("--deleted", action="store_true", help="include deleted ones")
    parsers["check"].add_argument("--json", action="store_true", help="print JSON")
    parsers["plot"].add_argument("--out", required=True, help="output .png")
    sep = parsers["separability"]
    sep.add_argument(
        "--from",
        dest="anchor",
        choices=("action", "onset", "start", "end"),
        default="action",
        help="where each window starts: the target's action_step (default), its onset, step 0, "
        "or the last steps",
    )
    sep.add_argument(
        "--seconds", type=float, nargs="+", default=[0.3], help="window length(s) in s"
    )
    sep.add_argument("--folds", type=int, default=5, help="cross-validation folds")
    sep.add_argument("--json", action="store_true", help="print JSON")
    parsers["export"].add_argument("--out", required=True, help="output .npz")
    parsers["export"].add_argument(
        "--no-deleted", action="store_true", help="leave soft-deleted trajectories out"
    )
    parsers["export"].add_argument(
        "--compress", action="store_true", help="deflate the signals (smaller, slower)"
    )
    parsers["relabel"].add_argument("label", help="class slug")
    parsers["tag"].add_argument("tags", nargs="+", metavar="TAG")
    parsers["untag"].add_argument("tags", nargs="+", metavar="TAG")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.data.store import Store

    action = args.action
    if action == "import":
        from smi_console.data.portable import import_new_store

        ids = import_new_store(args.file, args.out, mark_imported=args.mark_imported)
        print(f"imported {len(ids)} trajectories into {args.out}")
        return 0
    if action == "import-bag":
        return _import_bag(args)
    if action == "check":
        return _check(args)
    readonly = action in ("info", "list", "plot", "export", "separability")
    with Store.open(args.dir, readonly=readonly) as store:
        if action == "info":
            from smi_console.data.info import dataset_info, format_info

            info = dataset_info(store, ranges=not args.no_ranges)
            print(json.dumps(info, indent=2) if args.json else format_info(info))
        elif action == "list":
            _list(store, args)
        elif action == "plot":
            _plot(store, args.out)
        elif action == "separability":
            _separability(store, args)
        elif action == "export":
            from smi_console.data.portable import export_dataset

            s = export_dataset(
                store, args.out, include_deleted=not args.no_deleted, compress=args.compress
            )
            print(
                f"exported {s.n_trajectories} trajectories to {s.path} ({s.n_bytes / 1e6:.1f} MB)"
            )
        elif action == "relabel":
            store.relabel(args.id, args.label)
            print(f"trajectory {args.id} is now {args.label}")
        elif action in ("tag", "untag"):
            getattr(store, action)(args.id, *args.tags)
            print(f"trajectory {args.id} tags: {', '.join(store.record(args.id).meta.tags) or '-'}")
        elif action in ("delete", "restore"):
            getattr(store, action)(args.id)
            print(f"trajectory {args.id} {action}d")
        elif action == "undo":
            e = store.undo()
            print(f"undid {e.op} of trajectory {e.trajectory_id} ({e.after} -> {e.before})")
    return 0


def _import_bag(args: argparse.Namespace) -> int:
    from smi_console.data.bag_import import import_bag
    from smi_console.data.bag_layout import LABEL_TOPIC

    r = import_bag(
        args.bag,
        args.into,
        label_topic=args.label_topic or LABEL_TOPIC,
        mark_imported=args.mark_imported,
        progress=not args.no_progress,
    )
    skipped = f", skipped {r.skipped} already there" if r.skipped else ""
    made = " (new store)" if r.created else ""
    print(f"imported {len(r.ids)} trajectories into {args.into}{made}{skipped}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from smi_console.data.store import Store
    from smi_console.errors import CorruptFileError

    try:
        with Store.open(args.dir, readonly=True) as store:
            report = store.check()
    except CorruptFileError as exc:
        print(f"not ok: {exc}")
        return 1
    if args.json:
        print(json.dumps(report.__dict__ | {"problems": list(report.problems)}, indent=2))
    else:
        print(report)
    return 0 if report.ok else 1


def _list(store: Store, args: argparse.Namespace) -> None:
    recs = store.records(
        label=args.label,
        side=args.side,
        operator=args.operator,
        source=args.source,
        support=args.support,
        tag=args.tag,
        include_deleted=args.deleted,
    )
    print(f"{'id':>6} {'label':<17} {'side':<5} {'support':<9} {'operator':<12} {'source':<8} tags")
    for r in recs:
        m = r.meta
        flag = " (deleted)" if r.deleted else ""
        print(
            f"{r.id:>6} {m.label:<17} {m.side:<5} {m.support:<9} {m.operator:<12} "
            f"{m.source:<8} {','.join(m.tags)}{flag}"
        )


def _separability(store: Store, args: argparse.Namespace) -> None:
    from smi_console.classes import CLASS_SLUGS
    from smi_console.data.separability import separability

    arrays = store.arrays()
    actions = [r.meta.action_step for r in arrays.records]
    onsets = [r.meta.onset_step for r in arrays.records]
    results = [
        separability(
            arrays.X,
            arrays.y,
            CLASS_SLUGS,
            actions,
            onsets,
            anchor=args.anchor,
            seconds=s,
            folds=args.folds,
        )  # fmt: skip
        for s in args.seconds
    ]
    if args.json:
        print(json.dumps([r.to_dict() for r in results], indent=2))
        return
    unknown = sum(a is None for a in actions)
    if args.anchor == "action" and unknown:
        print(f"note: {unknown} trajectories have no action_step (their onset or step 0 is used)")
    for r in results:
        print(r)


def _plot(store: Store, out: str) -> None:
    try:
        from smi_console.data.plot import plot_dataset
    except ImportError as exc:
        if isinstance(exc, ModuleNotFoundError) and exc.name != "smi_console.data.plot":
            raise
        raise StoreError(
            "dataset plot is not available yet: smi_console.data.plot (from the generator) "
            "is not installed in this version"
        ) from None
    from pathlib import Path

    if not Path(out).parent.is_dir():
        raise StoreError(f"the folder {Path(out).parent} does not exist: create it first")
    plot_dataset(store, out)
    print(f"wrote {out}")
