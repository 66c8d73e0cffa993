"""The label topic: SkinLabel START/END pairs ↔ labelled spans of frames.

A span is one stored trajectory: the frames of one patch from the START's stamp to the
END's (inclusive). START and END carry the same patch and label; ``steps``,
``signal_sha256`` and ``meta_json`` may be in either (END's win), so a live labeller
can fill them in only when the span is over. ``meta_json`` is one JSON object with the
store id and every field of :class:`~smi_console.data.meta.TrajectoryMeta`.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Collection, Iterable, Iterator
from typing import Any, NamedTuple

from smi_console.classes import CLASS_SLUGS
from smi_console.data.bag_layout import END, START, PatchFrames, SkinTick, stamp_ns
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.records import params_json
from smi_console.errors import CorruptFileError, SmiError
from smi_console.skin.frame import SIDES, Side

log = logging.getLogger(__name__)


class LabelSpan(NamedTuple):
    """A labelled span of frames on one patch (a START/END pair of SkinLabel messages).

    ``meta`` is the metadata the label carried or, when it carried none, one built from
    the label and patch with source ``imported`` and the span's start as creation time.
    """

    side: Side
    start_ns: int  # stamp of the span's first frame
    end_ns: int  # stamp of its last frame (inclusive)
    label: str
    steps: int  # frames the label says the span holds; 0: not stated
    signal_sha256: str  # "": not stated
    meta: TrajectoryMeta
    tid: int | None  # the trajectory's id in the store it was exported from, if stated
    has_meta: bool  # the label carried full metadata (meta_json)


def meta_to_json(meta: TrajectoryMeta, tid: int | None = None) -> str:
    """All of ``meta`` (and the store id ``tid``) as the ``meta_json`` of a SkinLabel."""
    entry = {
        "id": tid,
        "label": meta.label,
        "side": meta.side,
        "support": meta.support,
        "operator": meta.operator,
        "source": meta.source,
        "seed": meta.seed,
        "onset_step": meta.onset_step,
        "action_step": meta.action_step,
        "prior_label": meta.prior_label,
        "tags": list(meta.tags),
        "params": json.loads(params_json(meta.params)),
        "created": meta.created,
    }
    return json.dumps(entry, sort_keys=True, allow_nan=False)


def meta_from_json(text: str, *, where: str) -> tuple[TrajectoryMeta, int | None]:
    """The metadata and store id that :func:`meta_to_json` wrote.

    Raises:
        CorruptFileError: not a JSON object with every field of :class:`TrajectoryMeta`.
    """
    try:
        entry = json.loads(text)
        tid = entry.get("id")
        meta = TrajectoryMeta(
            label=entry["label"],
            side=entry["side"],
            support=entry["support"],
            operator=entry["operator"],
            source=entry["source"],
            seed=entry["seed"],
            onset_step=entry["onset_step"],
            action_step=entry.get("action_step"),
            prior_label=entry["prior_label"],
            tags=tuple(entry["tags"]),
            params=dict(entry["params"]),
            created=float(entry["created"]),
        )
    except (ValueError, KeyError, TypeError, AttributeError, SmiError) as exc:
        raise CorruptFileError(
            f"{where}: meta_json is not valid trajectory metadata ({exc})"
        ) from None
    if tid is not None and (isinstance(tid, bool) or not isinstance(tid, int) or tid < 1):
        raise CorruptFileError(f"{where}: meta_json has an invalid trajectory id {tid!r}")
    return meta, tid


def pair_labels(
    messages: Iterable[Any], *, sides: Collection[Side], where: str
) -> tuple[LabelSpan, ...]:
    """Pair decoded SkinLabel messages (in bag order) into spans, in start order.

    Args:
        messages: SkinLabel messages as rosbags decodes them.
        sides: the patches that have a skin topic; a label on another is refused.
        where: the bag and label topic, for messages.

    Raises:
        CorruptFileError: a START twice, an END without a START, an unknown event, patch or
            class, START and END that disagree, or metadata that does not parse.
    """
    open_: dict[Side, Any] = {}
    spans: list[LabelSpan] = []
    for msg in messages:
        at = f"{where} at {stamp_ns(msg.header.stamp)} ns"
        side = msg.patch
        if side not in SIDES or side not in sides:
            raise CorruptFileError(
                f"{at}: patch {side!r} is not one with a skin topic ({', '.join(sides)})"
            )
        if msg.event == START:
            if side in open_:
                raise CorruptFileError(f"{at}: a second START on {side} before an END")
            open_[side] = msg
        elif msg.event == END:
            if side not in open_:
                raise CorruptFileError(f"{at}: an END on {side} without a START")
            spans.append(_span(open_.pop(side), msg, at))
        else:
            raise CorruptFileError(f"{at}: event {msg.event} is neither START (0) nor END (1)")
    for side, msg in open_.items():
        log.warning(
            "%s: the %s label on %s at %d ns has no END (the bag ends inside it): skipped",
            where, msg.label, side, stamp_ns(msg.header.stamp),
        )  # fmt: skip
    return tuple(sorted(spans, key=lambda s: (s.start_ns, s.side)))


def cut_spans(
    spans: Iterable[LabelSpan], ticks: Iterable[SkinTick], *, sides: Collection[Side], where: str
) -> Iterator[tuple[LabelSpan, PatchFrames]]:
    """Each span with its frames, streamed: one span a patch is held at a time.

    A span is cut as soon as a frame of any patch lies past its end, so spans come in
    the order they end (ties: left first).

    Args:
        spans: the spans, e.g. from :func:`pair_labels`.
        ticks: the frames of every patch in ``sides``, in bag order.
        sides: the patches ``ticks`` holds.
        where: the bag, for messages.

    Yields:
        ``(span, frames)``; frames outside every span are left out.

    Raises:
        CorruptFileError: a patch's frames are not in stamp order, or a frame arrives
            after a frame of the other patch a span later (the span was cut without it).
    """
    ordered = sorted(spans, key=lambda s: s.end_ns, reverse=True)
    pending = {side: [s for s in ordered if s.side == side] for side in sides}  # next last
    held: dict[Side, list[SkinTick]] = {side: [] for side in sides}
    last: dict[Side, int] = {}
    cut_until: dict[Side, int] = {}

    def due(before: int | None) -> Iterator[tuple[LabelSpan, PatchFrames]]:
        while heads := [
            s for s in sides if pending[s] and (before is None or pending[s][-1].end_ns < before)
        ]:
            side = min(heads, key=lambda s: pending[s][-1].end_ns)
            span = pending[side].pop()
            yield span, PatchFrames.stack(side, held[side])
            held[side], cut_until[side] = [], span.end_ns

    for tick in ticks:
        side, ns = tick.side, tick.stamp_ns
        if ns < last.get(side, ns):
            raise CorruptFileError(
                f"{where}: the {side} frames are not in stamp order (seq {tick.seq})"
            )
        if ns <= cut_until.get(side, -1):
            raise CorruptFileError(
                f"{where}: the {side} frame seq {tick.seq} arrives after a later frame of the "
                "other patch ended its span; the bag's patches are out of step"
            )
        last[side] = ns
        yield from due(ns)
        if pending[side] and pending[side][-1].start_ns <= ns:
            held[side].append(tick)
    yield from due(None)


def _span(start: Any, end: Any, at: str) -> LabelSpan:
    side: Side = start.patch
    t0, t1 = stamp_ns(start.header.stamp), stamp_ns(end.header.stamp)
    if start.label != end.label:
        raise CorruptFileError(f"{at}: END says {end.label!r}, its START {start.label!r}")
    if start.label not in CLASS_SLUGS:
        raise CorruptFileError(
            f"{at}: unknown class {start.label!r}; valid: {', '.join(CLASS_SLUGS)}"
        )
    if t1 < t0:
        raise CorruptFileError(f"{at}: END is earlier than its START ({t0} ns)")
    text = end.meta_json or start.meta_json
    if text:
        meta, tid = meta_from_json(text, where=at)
        if (meta.label, meta.side) != (start.label, side):
            raise CorruptFileError(
                f"{at}: meta_json says {meta.label} on {meta.side}, the label {start.label} "
                f"on {side}"
            )
    else:
        meta, tid = TrajectoryMeta(start.label, side, source="imported", created=t0 / 1e9), None
    steps = int(end.steps or start.steps)
    sha = str(end.signal_sha256 or start.signal_sha256)
    return LabelSpan(side, t0, t1, start.label, steps, sha, meta, tid, bool(text))
