"""``smi-console skin-send``: the patches' driver, emulated (UDP, docs/skin-protocol.md)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "skin-send",
        help="send skin frames over UDP as the patches' driver would (tests, demos)",
        description=(
            "Send both patches' frames in the skin wire protocol to a console started with "
            "--source udp://HOST:PORT: from the simulation (the simulated hands perform "
            "motions in turn) or from a store, with optional loss, jitter and duplicates."
        ),
    )
    p.add_argument(
        "--from",
        dest="source",
        default="sim",
        help="sim (default: the simulated hands), store:DIR or replay:STORE_OR_NPY",
    )
    p.add_argument("--to", required=True, help="the receiver, udp://HOST:PORT")
    p.add_argument("--rate", type=float, default=100.0, help="frames per second (default 100)")
    p.add_argument("--loss", type=float, default=0.0, help="probability a datagram is lost")
    p.add_argument("--jitter", type=float, default=0.0, help="delay each datagram by 0..MS ms")
    p.add_argument("--duplicate", type=float, default=0.0, help="probability of a duplicate")
    p.add_argument(
        "--encoding", choices=("float32", "counts"), default="float32", help="value encoding"
    )
    p.add_argument("--seconds", type=float, default=None, help="stop after this long")
    p.add_argument("--once", action="store_true", help="a recording: send it once, no loop")
    p.add_argument("--motions", default="", help="sim: comma-separated motions (default: all)")
    p.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    p.add_argument("--seed", type=int, default=0)
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.classes import CLASS_SLUGS
    from smi_console.errors import SourceError, check_choice
    from smi_console.sources.sender import (
        SendConfig,
        parse_target,
        recorded_frames,
        send,
        sim_frames,
    )

    to = parse_target(args.to)
    cfg = SendConfig(
        rate_hz=args.rate,
        loss=args.loss,
        jitter_ms=args.jitter,
        duplicate=args.duplicate,
        encoding=args.encoding,
        seed=args.seed,
    )
    if args.source == "sim":
        motions = tuple(m for m in args.motions.split(",") if m)
        for m in motions:
            check_choice("contact-motion class", m, CLASS_SLUGS)
        frames = sim_frames(support=args.support, seed=args.seed, motions=motions)
    elif args.source.startswith(("store:", "replay:")):
        path = args.source.partition(":")[2]
        frames = recorded_frames(path, loop=not args.once)
    else:
        raise SourceError(f"--from {args.source!r}: expected sim, store:DIR or replay:PATH")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    print(f"sending to udp://{to[0]}:{to[1]} at {cfg.rate_hz:g} Hz (Ctrl-C stops)", flush=True)
    report = send(frames, to, cfg, seconds=args.seconds, stop=stop)
    print(
        f"{report.frames} frames, {report.sent} datagrams sent, {report.lost} lost, "
        f"{report.duplicated} duplicated in {report.seconds:.1f} s",
        file=sys.stderr,
    )
    return 0
