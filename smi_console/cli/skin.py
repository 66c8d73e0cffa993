"""``smi-console skin health SOURCE``: is every cell of the patches alive and sane?"""

from __future__ import annotations

import argparse
import json


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from smi_console.sources.spec import SOURCE_HELP

    p = sub.add_parser("skin", help="the patches themselves: health of every cell and stream")
    ssub = p.add_subparsers(dest="skin_command", metavar="ACTION", required=True)
    h = ssub.add_parser(
        "health",
        help="dead, stuck, saturated channels, noise, drift, accelerometer bias; stream rate",
        description=(
            "Gather frames from SOURCE and judge every cell's channels (dead, stuck, "
            "saturated, noise floor, baseline drift, accelerometer bias against gravity at "
            "rest) and the stream (rate, drops, latency). Exit 1 when a cell is bad. "
            "See docs/skin-health.md."
        ),
    )
    h.add_argument("source", metavar="SOURCE", help=SOURCE_HELP)
    h.add_argument(
        "--seconds", type=float, default=20.0, help="how long to gather frames (default 20)"
    )
    h.add_argument("--json", action="store_true", help="print the full report as JSON")
    h.add_argument("--seed", type=int, default=0, help="sim: sensor-noise seed")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.errors import SourceError
    from smi_console.skin.health import assess
    from smi_console.sources.collect import collect
    from smi_console.sources.spec import parse_source

    if not args.seconds > 0:
        raise SourceError(f"--seconds must be > 0, got {args.seconds}")
    spec = parse_source(args.source)
    got = collect(spec, args.seconds, seed=args.seed)
    if len(got.frames) < 2:
        raise SourceError(f"{spec}: fewer than 2 frames in {args.seconds:g} s; nothing to judge")
    report = assess(
        got.frames, stamps=got.stamps, seq=got.seq, arrival=got.arrival, valid=got.valid
    )
    out = report.to_json()
    if got.stream is not None:
        from dataclasses import asdict

        out["network"] = asdict(got.stream)
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        _print(out, str(spec))
    return 1 if report.verdict == "bad" else 0


def _print(out: dict, name: str) -> None:
    st = out["stream"]
    print(f"{name}: {st['frames']} frames over {st['duration_s']:.1f} s, verdict {out['verdict']}")
    for side, p in out["patches"].items():
        c = p["counts"]
        print(
            f"  {side:<5} {p['verdict']:<4} cells ok {c['ok']}, warn {c['warn']}, bad {c['bad']}"
            f"  (at rest {p['rest_s']:.1f} s)"
        )
        for note in p["notes"]:
            print(f"        note: {note}")
    rate = st["rate_hz"]
    print(f"  stream: {rate:.1f} Hz" if rate else "  stream: rate unknown", end="")
    lat = st["latency_ms"]
    print(f", drops {st['drops']}" + (f", latency median {lat['median']:.1f} ms" if lat else ""))
    net = out.get("network")
    if net:
        print(
            f"  network: received {net['received']}, lost {net['lost']}, late {net['late']}, "
            f"reordered {net['reordered']}, duplicated {net['duplicated']}, "
            f"malformed {net['malformed']}"
        )
    for problem in out["problems"]:
        print(f"  - {problem}")
