"""Which trajectories a model knew, by content: the ``trained.json`` of a model folder.

:func:`~smi_console.classifier.pipeline.train_model` writes the content keys (the first
16 hex digits of each trajectory's ``signal_sha256``) of the trajectories a model trained
and validated on (for a warm start, with everything its base model knew). Content, not
store ids: a copy of a store, or another store holding the same recordings, gives a
trajectory the same key, and a store's ids say nothing about a model trained elsewhere.
A quick update (:mod:`smi_console.classifier.replay`) trains on what its base did not
know; the console's Data tab marks those recordings as new.

A warm start also carries its lineage's **origin**: what the first model of the chain
(one trained without a base) knew. The console's verdict reads the recordings made since
then as the new operator's or new motions' (:mod:`smi_console.classifier.compare`), so its
evidence grows round by round instead of restarting with every retrain. A record without
an origin is its own (the model is a first one).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from smi_console.errors import ModelError

TRAINED_FILE = "trained.json"
KEY_DIGITS = 16  # 64 bits of the SHA-256: a collision among 10^5 trajectories ~ 3e-10


def signal_key(sha256: str) -> str:
    """The content key of a trajectory (a prefix of its signals' SHA-256)."""
    return sha256[:KEY_DIGITS]


Part = Literal["all", "train", "val", "origin"]


def write_trained(
    model_dir: str | Path,
    train: Iterable[str],
    val: Iterable[str],
    origin: Iterable[str] | None = None,
) -> Path:
    """Write ``trained.json`` (the keys of the training and the validation trajectories,
    given as ``signal_sha256`` values or keys, and for a warm start its lineage's origin)
    into ``model_dir``, atomically."""
    path = Path(model_dir) / TRAINED_FILE
    body: dict[str, object] = {
        "format": "smi-trained/1",
        "key": f"signal_sha256[:{KEY_DIGITS}]",
        "train": sorted({signal_key(s) for s in train}),
        "val": sorted({signal_key(s) for s in val}),
    }
    if origin is not None:
        body["origin"] = sorted({signal_key(s) for s in origin})
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(body, separators=(",", ":")) + "\n")
    tmp.replace(path)
    return path


@dataclass(frozen=True)
class Trained:
    """A model's ``trained.json``: the keys it trained and validated on, and its lineage's
    origin (its own keys for a first model)."""

    train: frozenset[str]
    val: frozenset[str]
    origin: frozenset[str]

    @property
    def known(self) -> frozenset[str]:
        """Every key the model trained or validated on."""
        return self.train | self.val


def load_trained(model_dir: str | Path) -> Trained | None:
    """A model folder's record, read once; ``None`` when it has none (a model from before
    it).

    Raises:
        ModelError: the file exists but is not such a record.
    """
    path = Path(model_dir) / TRAINED_FILE
    if not path.is_file():
        return None
    try:
        body = json.loads(path.read_text())
        train = frozenset(str(k) for k in body["train"])
        val = frozenset(str(k) for k in body["val"])
        origin = frozenset(str(k) for k in body["origin"]) if "origin" in body else train | val
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ModelError(
            f"{path} is not a record of trained trajectories ({exc}); delete it to treat "
            "every trajectory as new"
        ) from exc
    return Trained(train, val, origin)


def read_trained(model_dir: str | Path, part: Part = "all") -> frozenset[str] | None:
    """The keys a model trained (``part="train"``), validated (``"val"``) or either
    (``"all"``) on, or those its lineage's first model knew (``"origin"``: its own
    ``"all"`` for a first model); ``None`` when its folder has no record (a model from
    before it).

    Raises:
        ModelError: the file exists but is not such a record.
    """
    record = load_trained(model_dir)
    if record is None:
        return None
    return record.known if part == "all" else getattr(record, part)
