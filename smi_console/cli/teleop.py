"""``smi-console teleop --script FILE``: scripted contact motions through the live chain."""

from __future__ import annotations

import argparse
import json


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "teleop",
        help="perform a script of contact motions on the simulated robot (headless)",
        description=(
            "The simulated hand performs the script's motions on the robot's patches; the "
            "classifier, mapping, safety and IK run live; a summary is printed."
        ),
    )
    p.add_argument("--script", required=True, help="JSON list of steps (see docs/teleop.md)")
    p.add_argument("--model", help="classifier directory (default: none, nothing moves)")
    p.add_argument("--mapping", help="mapping TOML file (default: the packaged mapping.toml)")
    p.add_argument("--support", choices=("elastomer", "pla"), default="elastomer")
    p.add_argument(
        "--operator",
        default=None,
        metavar="NAME|PATH.toml",
        help="the simulated operator: a built-in profile or an operator file "
        "(docs/operators.md); its hand performs every step, and its habits every step that "
        "names no operator of its own (default: alice's, the default hand)",
    )
    p.add_argument("--seed", type=int, default=0, help="operator variation and sensor noise")
    p.add_argument("--realtime", action="store_true", help="tick at wall-clock speed")
    p.add_argument("--json", action="store_true", help="print the full summary as JSON")
    p.add_argument("--out", help="also write the JSON summary to this file")
    return p


def run(args: argparse.Namespace) -> int:
    from smi_console.control.loop import LoopConfig, TeleopLoop
    from smi_console.control.mapping import MappingConfig
    from smi_console.control.script import load_script, run_script
    from smi_console.sources.sim import SimSource, build_teleop_scene

    steps, gap = load_script(args.script)
    hand = None
    if args.operator is not None:  # its hand; steps that name no operator play its habits
        from smi_console.sim.operators import get_operator

        hand = get_operator(args.operator).hand
    classifier, name = None, None
    if args.model:
        from pathlib import Path

        from smi_console.classifier.stream import StreamingClassifier

        classifier, name = StreamingClassifier.load(args.model), Path(args.model).name
    scene = build_teleop_scene(args.support, hand=hand, seed=args.seed)
    source = SimSource(scene, seed=args.seed, operator=args.operator or "default")
    config = LoopConfig(mapping=MappingConfig.load(args.mapping))
    loop = TeleopLoop(scene, source, classifier, config, model_name=name)
    summary = run_script(loop, steps, gap, realtime=args.realtime)
    text = json.dumps(summary, indent=1 if args.json else None, default=float)
    if args.out:
        from pathlib import Path

        Path(args.out).write_text(text)
    if args.json:
        print(text)
        return 0
    print(f"model: {summary['model']}")
    for s in summary["steps"]:
        side = {"left": 0, "right": 1}.get(s["patch"] or "", 1)
        print(
            f"{s['t0']:7.2f}-{s['t1']:6.2f}s {s['patch'] or '-':>5} {s['motion'] or 'pause':<17}"
            f" -> {s['predicted'][side]:<17} cmd {s['mean_commands'][side]}"
        )
    print(f"safety: {summary['safety']['counts']}  ik failures: {summary['safety']['ik_failures']}")
    lat = summary["latency_ms"]
    print(f"contact-to-command latency: median {lat['median']} ms over {lat['samples']} contacts")
    return 0
