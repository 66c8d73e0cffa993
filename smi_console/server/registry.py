"""A folder of model versions with an active pointer and rollback.

Layout::

    models/
      registry.json          {"active": "v0003", "versions": [{...}, ...]}
      v0001/                 one classifier checkpoint folder per version
      v0002/ ...

Each entry records the version name, its folder, the data hash it was trained on, its
validation metrics, the creation date and a note. ``registry.json`` is replaced
atomically, so a crash never leaves a half-written registry.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from smi_console.errors import ModelError, UnknownNameError

_FILE = "registry.json"


def normalize_metrics(metrics: dict[str, Any]) -> dict[str, Any]:
    """Metrics as the console shows them: ``acc``, ``per_class`` (class order), ``confusion``,
    and where known ``ceiling``, ``acc_after_action`` and ``acc_last``.

    Accepts the console's own retrain metrics and a checkpoint's ``model.json`` metrics
    (``val_acc`` and a ``validation`` block with ``per_class_acc`` by slug).
    """
    from smi_console.classes import CLASS_SLUGS

    out = dict(metrics)
    val = metrics.get("validation") if isinstance(metrics.get("validation"), dict) else {}
    if out.get("acc") is None:
        out["acc"] = val.get("acc", metrics.get("val_acc", metrics.get("best_val_acc")))
    if out.get("per_class") is None:
        pc = metrics.get("per_class_acc") or val.get("per_class_acc")
        if isinstance(pc, dict):
            out["per_class"] = [pc.get(c) for c in CLASS_SLUGS]
    if out.get("confusion") is None and val.get("confusion") is not None:
        out["confusion"] = val["confusion"]
    for key in ("ceiling", "acc_after_action", "acc_last"):  # what the data allow, beside
        if out.get(key) is None and val.get(key) is not None:
            out[key] = val[key]
    return out


@dataclass(frozen=True)
class ModelVersion:
    """One registered model.

    Attributes:
        version: ``v0001``, ``v0002``, ...
        path: folder holding the checkpoint.
        data_hash: hash of the dataset it was trained on (``""`` if unknown).
        metrics: validation metrics (``acc``, ``per_class``, ``confusion``, ...).
        created: seconds since the epoch.
        note: where it came from (``shipped``, ``retrain``, ``imported``).
    """

    version: str
    path: str
    data_hash: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    created: float = field(default_factory=time.time)
    note: str = ""


class ModelRegistry:
    """Versions of the classifier in one folder; thread-safe.

    Args:
        root: the registry folder (created if missing).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        if not (self.root / _FILE).exists():
            self._write({"active": None, "versions": []})

    def _read(self) -> dict[str, Any]:
        try:
            return json.loads((self.root / _FILE).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ModelError(f"model registry {self.root / _FILE} is unreadable: {exc}") from exc

    def _write(self, doc: dict[str, Any]) -> None:
        fd, tmp = tempfile.mkstemp(dir=self.root, prefix=".registry-", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump(doc, f, indent=2, default=float)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.root / _FILE)

    def versions(self) -> list[ModelVersion]:
        """All versions, oldest first."""
        return [ModelVersion(**v) for v in self._read()["versions"]]

    def active(self) -> ModelVersion | None:
        """The active version, ``None`` when none is."""
        doc = self._read()
        return next(
            (ModelVersion(**v) for v in doc["versions"] if v["version"] == doc["active"]), None
        )

    def get(self, version: str) -> ModelVersion:
        """One version by name; raises :class:`UnknownNameError` listing the valid ones."""
        vs = self.versions()
        for v in vs:
            if v.version == version:
                return v
        raise UnknownNameError("model version", version, [v.version for v in vs])

    def new_folder(self) -> tuple[str, Path]:
        """Reserve the next version name and its (empty) folder."""
        with self._lock:
            names = {v.version for v in self.versions()}
            names |= {p.name for p in self.root.iterdir() if p.is_dir()}
            i = 1
            while f"v{i:04d}" in names:
                i += 1
            path = self.root / f"v{i:04d}"
            path.mkdir()
            return path.name, path

    def add(
        self,
        folder: str | Path,
        *,
        version: str | None = None,
        data_hash: str = "",
        metrics: dict[str, Any] | None = None,
        note: str = "",
        copy: bool = False,
    ) -> ModelVersion:
        """Register a checkpoint folder (copied into the registry when ``copy``)."""
        src = Path(folder)
        if not src.is_dir():
            raise ModelError(f"model folder {src} does not exist")
        if copy or version is None:
            version, dst = self.new_folder()
            if copy:
                shutil.copytree(src, dst, dirs_exist_ok=True)
            else:
                dst.rmdir()
                dst = src
        else:
            dst = src
        entry = ModelVersion(version, str(dst), data_hash, dict(metrics or {}), time.time(), note)
        with self._lock:
            doc = self._read()
            doc["versions"] = [v for v in doc["versions"] if v["version"] != version]
            doc["versions"].append(asdict(entry))
            self._write(doc)
        return entry

    def activate(self, version: str) -> ModelVersion:
        """Make ``version`` the active one (what the live loop should load)."""
        entry = self.get(version)
        with self._lock:
            doc = self._read()
            doc["active"] = version
            self._write(doc)
        return entry

    def previous(self) -> ModelVersion:
        """The version registered before the active one (what :meth:`rollback` activates)."""
        vs = self.versions()
        act = self.active()
        if act is None or len(vs) < 2:
            raise ModelError("nothing to roll back to: fewer than two versions or none active")
        i = [v.version for v in vs].index(act.version)
        if i == 0:
            raise ModelError(f"{act.version} is the oldest version; nothing to roll back to")
        return vs[i - 1]

    def rollback(self) -> ModelVersion:
        """Activate the version registered before the active one."""
        return self.activate(self.previous().version)
