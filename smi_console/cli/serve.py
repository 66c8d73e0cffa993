"""``smi-console serve``: the operator console (live loop, 3D view, API, pages) in one process."""

from __future__ import annotations

import argparse
import signal
import threading
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "serve",
        help="start the browser console (prints one URL)",
        description="Start the live loop, the viser 3D view and the web console; print one URL.",
    )
    p.add_argument("--host", default="127.0.0.1", help="bind address (non-loopback needs a token)")
    p.add_argument("--port", type=int, default=8000, help="HTTP port (0: a free one)")
    p.add_argument(
        "--viser-port",
        type=int,
        default=0,
        help="viser's own loopback port (default 0: a free one); the page reaches it via /viser/",
    )
    p.add_argument(
        "--view-fps",
        type=int,
        default=30,
        help="frame-rate cap of the 3D view in the browser (0: uncapped; default 30)",
    )
    p.add_argument(
        "--data", type=Path, default=None, help="dataset folder (default ~/.smi-console/data)"
    )
    p.add_argument(
        "--models", type=Path, default=None, help="model registry (default ~/.smi-console/models)"
    )
    p.add_argument("--model", default=None, help="model folder or registry version to activate")
    p.add_argument("--token", default=None, help="access token (generated for non-loopback hosts)")
    p.add_argument(
        "--source",
        default="sim",
        metavar="SOURCE",
        help="where skin frames come from: sim (default: the simulated hands), "
        "replay:STORE_OR_NPY, udp://HOST:PORT (the skin's driver, see docs/skin-protocol.md) "
        "or bag:BAG (a ROS 2 bag); the robot is simulated in every case",
    )
    p.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    p.add_argument(
        "--operator",
        default="default",
        metavar="NAME|PATH.toml",
        help="the simulated operator (a built-in name or an operator file, docs/operators.md):"
        " its hand is the scene's and injections play its habits (--source sim)",
    )
    p.add_argument(
        "--task",
        choices=("none", "coffee", "box", "cart"),
        default="none",
        help="start in a demonstration task's scene (the page's task picker changes it)",
    )
    p.add_argument(
        "--train-priority",
        choices=("idle", "nice"),
        default="idle",
        help="idle: retraining only uses CPU the live loop leaves; nice: niceness +10 only",
    )
    p.add_argument(
        "--train-threads",
        type=int,
        default=None,
        metavar="N",
        help="torch threads of a retrain (default: the cores beyond two, 1 to 4, at idle "
        "priority; 1 at nice)",
    )
    p.add_argument(
        "--loop",
        choices=("process", "thread"),
        default="process",
        help="run the live loop in a process of its own (default: it keeps real time beside "
        "browser clients and a retrain) or on a thread of the server",
    )
    p.add_argument("--no-viser", action="store_true", help="do not start the 3D view")
    p.add_argument("--no-sim", action="store_true", help="no physics: an idle loop (API work)")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.errors import ConfigError
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig
    from smi_console.sources.spec import parse_source

    cfg = ServerConfig(
        host=args.host,
        port=args.port,
        viser_port=args.viser_port,
        token=args.token,
        data_dir=args.data,
        models_dir=args.models,
        viser=not args.no_viser,
        train_priority=args.train_priority,
        train_threads=args.train_threads,
        view_fps=args.view_fps,
        loop=args.loop,
    )
    source = parse_source(args.source)
    if args.operator != "default":
        if source.kind != "sim":
            raise ConfigError("--operator is the simulated operator: it needs --source sim")
        from dataclasses import replace

        from smi_console.sim.operators import get_operator

        get_operator(args.operator)  # a bad name or file: one line before anything starts
        source = replace(source, operator=args.operator)
    console = build_console(
        ServeOptions(
            config=cfg,
            model=args.model,
            simulate=not args.no_sim,
            source=source,
            support=args.support,
            task=args.task,
        )
    )
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    url = console.start()
    for b in console.state.extra_status()["banners"]:
        print(f"note: {b}")
    print(f"SMI Console: {url}", flush=True)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        print("stopping", flush=True)
        console.stop()
    return 0
