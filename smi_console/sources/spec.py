"""Naming a source on the command line, and opening it with the robot it drives.

``sim`` | ``replay:PATH`` | ``udp://HOST:PORT`` | ``bag:PATH`` (:func:`parse_source`).
:func:`open_live` gives the robot scene and the source for the live loop: the simulated
source needs the scene with the operator hands; every other source drives the same robot
without them. Adding a source: a module here with the :class:`~.base.FrameSource`
protocol, its kind in :data:`~.base.SOURCE_KINDS`, and one branch in :func:`open_source`.
"""

from __future__ import annotations

from dataclasses import dataclass

from smi_console.errors import ConfigError, SourceError

from .base import SOURCE_KINDS, FrameSource, SourceKind

SOURCE_HELP = "sim | replay:STORE_OR_NPY | udp://HOST:PORT | bag:BAG"


@dataclass(frozen=True)
class SourceSpec:
    """A source as named on the command line.

    Attributes:
        kind: which source.
        target: its path or address (empty for ``sim``).
        operator: for ``sim``, the simulated operator: a built-in name or an operator
            file (``PATH.toml``); its hand is the scene's, and injections that name no
            operator play its habits ("default": the first built-in's habits on the
            default hand).
    """

    kind: SourceKind
    target: str = ""
    operator: str = "default"

    def __str__(self) -> str:
        if self.kind == "sim":
            return "sim"
        return self.target if self.kind == "udp" else f"{self.kind}:{self.target}"


def parse_source(text: str) -> SourceSpec:
    """``sim``, ``replay:PATH``, ``udp://HOST:PORT`` or ``bag:PATH`` as a :class:`SourceSpec`."""
    text = text.strip()
    if text == "sim":
        return SourceSpec("sim")
    if text.startswith("udp://"):
        from .network import parse_udp

        parse_udp(text)  # checks it
        return SourceSpec("udp", text)
    kind, sep, target = text.partition(":")
    if sep and kind in SOURCE_KINDS and kind not in ("sim", "udp") and target:
        return SourceSpec(kind, target)  # type: ignore[arg-type]
    raise SourceError(f"unknown source {text!r}: expected {SOURCE_HELP}")


def open_source(spec: SourceSpec, *, scene=None, seed: int = 0, loop: bool = True) -> FrameSource:
    """The source ``spec`` names (``scene``: the robot scene with hands, for ``sim``).

    Args:
        spec: what to open.
        scene: for ``sim``, the scene built by :func:`~.sim.build_teleop_scene`.
        seed: the simulated operator's seed.
        loop: recordings start again at their end.
    """
    if spec.kind == "sim":
        from .sim import SimSource

        if scene is None:
            raise SourceError("the simulated source needs its scene (open_live builds it)")
        return SimSource(scene, seed=seed, operator=spec.operator)
    if spec.kind == "replay":
        from .replay import open_replay

        return open_replay(spec.target, loop=loop)
    if spec.kind == "udp":
        from .network import UdpSource, parse_udp

        host, port = parse_udp(spec.target)
        return UdpSource(host, port)
    if spec.kind == "bag":
        from .bag import open_bag

        return open_bag(spec.target, loop=loop)
    raise SourceError(f"unknown source kind {spec.kind!r}")  # pragma: no cover


def open_live(spec: SourceSpec, *, support: str = "elastomer", seed: int = 0, task: str = "none"):
    """``(scene, source)`` for the live loop: the robot scene, and the source driving it.

    ``task``: a demonstration's scene ("coffee", "box", "cart"; with the simulated skin
    only: the task's operator acts through the simulated hands).

    Raises:
        ConfigError: a task scene asked for with another source.
    """
    from .sim import build_robot_scene, build_teleop_scene

    if spec.kind == "sim":
        hand = None
        if spec.operator != "default":
            from smi_console.sim.operators import get_operator

            hand = get_operator(spec.operator).hand
        scene = build_teleop_scene(support, hand=hand, seed=seed, task=task)
        return scene, open_source(spec, scene=scene, seed=seed)
    if task != "none":
        raise ConfigError(
            f"the {task} task's scene needs the simulated skin: serve with --source sim"
        )
    source = open_source(spec)
    try:
        return build_robot_scene(support, seed=seed), source
    except BaseException:
        source.close()
        raise
