"""``smi-console loop simulate``: the iterative collection loop (the paper's trick 3), run
as a person at the console would run it, and measured round by round.

A console is started on loopback (real HTTP, the live loop in its own process, the
simulated operator of ``--operator``) over a *copy* of the dataset: the given store is
never written. Its registry holds the given model, active. Then, per round:

1. **Use.** The person performs each of the 17 motions once, live, on a patch drawn at
   random, in the order of the console's "record next" suggestions (the suggested
   classes first, then the rest). It watches the predicted class over the second half of
   the motion; when the performed class is not the prediction most of that time, the
   motion was misrecognised and the person presses *that was wrong* with the right
   label (``POST /api/record/wrong``: the last 3.75 s are stored).
2. **Record.** It tops the round up to ``per_round`` recordings with guided ones
   (perform, ``POST /api/record``), the misrecognised classes first, then the
   suggestions.
3. **Retrain** (``POST /api/train``, the console's default: a quick update warm-started
   from the active model) and wait for it; the retrain's wall time is the job's.
4. **Compare and activate**: the console's comparison measures the active model and the
   new one on the same validation trajectories, apart on the recordings made since the
   lineage's first model and on the known ones (:mod:`smi_console.classifier.compare`);
   the new one is activated only if the console's verdict says it is better.
5. **Measure** the active model (in this process, read-only) on a held-out test set of
   the new operator, drawn once before round 1 by the generator with its own seed and
   never recorded, and on the original validation trajectories of the model (which
   shows forgetting).

Assumption (marked as one in docs/results/iterative-loop.md): the simulated person
judges a motion misrecognised when the console shows another class for at least half
of the motion's second half; a real person watches the same bars.
"""

from __future__ import annotations

import shutil
import sqlite3
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.errors import ConfigError, StoreError
from smi_console.loop.client import ConsoleAPIError, ConsoleClient
from smi_console.server.routers.train import QUICK_REPLAY, QUICK_REPLAY_EACH_EPOCH

Support = Literal["elastomer", "pla"]
HOLD_S = 3.75  # one motion: a trajectory's length (375 steps at 100 Hz)
REST_S = 0.6  # between motions: the hand parks and the skin settles
POLL_S = 0.1  # how often the person looks at the bars (GET /api/status)
RECOGNISED_SHARE = 0.5  # of the second half of a motion showing the performed class


@dataclass(frozen=True)
class LoopConfig:
    """A simulated loop.

    Attributes:
        model: the model folder to start from (its ``trained.json`` names its original
            validation trajectories).
        data: the store it was trained on (copied; never written).
        operator: the new operator, a built-in name or an operator file.
        rounds: rounds of use, record, retrain.
        per_round: recordings per round (corrections plus guided ones).
        test_per_class: held-out trajectories of the new operator per class.
        seed: the person's choices, the console's sensors and the held-out set.
        epochs: each retrain's epochs (``None``: the console's default).
        replay: known trajectories a quick update replays (``None``: a full fine-tune).
        replay_each_epoch: draw them afresh each epoch (else once for the update).
        support: the patches' support.
        work: where the copy, the registry and the held-out set go (default: a temporary
            folder, removed at the end).
        test_data: a held-out store of the new operator to use instead of generating one.
        classes: the motions the person performs live (default all 17; fewer: a test).
    """

    model: Path
    data: Path
    operator: str
    rounds: int = 3
    per_round: int = 17
    test_per_class: int = 4
    seed: int = 0
    epochs: int | None = None
    replay: int | None = QUICK_REPLAY
    replay_each_epoch: bool = QUICK_REPLAY_EACH_EPOCH
    support: Support = "elastomer"
    work: Path | None = None
    test_data: Path | None = None
    classes: tuple[str, ...] = CLASS_SLUGS

    def __post_init__(self) -> None:
        if self.rounds < 1 or self.per_round < 1 or self.test_per_class < 1:
            raise ConfigError("rounds, per-round and test-per-class must be at least 1")
        if self.epochs is not None and self.epochs < 1:
            raise ConfigError(f"epochs must be at least 1, got {self.epochs}")
        unknown = [c for c in self.classes if c not in CLASS_SLUGS]
        if unknown or not self.classes:
            raise ConfigError(f"unknown or no classes {unknown}; valid: {', '.join(CLASS_SLUGS)}")


@dataclass(frozen=True)
class Scores:
    """A model on a set of trajectories (:class:`~smi_console.classifier.evaluate.Metrics`).

    Attributes:
        acc: eq. 11 over every step.
        ceiling: the share of steps at or after the action (what the data allow).
        acc_after_action: over the steps at or after the action.
        acc_last: at each trajectory's last step.
        n: trajectories.
    """

    acc: float
    ceiling: float
    acc_after_action: float
    acc_last: float
    n: int


@dataclass(frozen=True)
class RoundReport:
    """One round (round 0: the starting model, before any recording).

    Attributes:
        round: 0, 1, 2, ...
        recordings: the new operator's recordings in the store after the round.
        corrections: of this round's, saved with "that was wrong".
        guided: of this round's, recorded with "record".
        live_recognised: share of this round's live motions the console recognised.
        retrain_s: the retrain's wall time (the job's start to its end).
        candidate: the version the round's retrain registered.
        candidate_acc: its eq. 11 on the console's validation trajectories.
        baseline_acc: the active model's eq. 11 on the same trajectories.
        fresh_val: validation recordings made since the lineage's first model (the
            new operator's, unseen by both models).
        fresh_after: ``(active, candidate)`` ACC after the action on those.
        activated: the candidate became the active model.
        active: the active version after the round.
        new_operator: the active model on the new operator's held-out set.
        original: the active model on the original validation trajectories.
        seconds: the round's wall time.
        candidate_new_operator: the candidate on the held-out set (also when kept out).
        candidate_original: the candidate on the original validation trajectories.
        retrain_rtf: the live loop's real-time factor while the retrain ran (simulated
            seconds per wall second; 1: it kept real time).
    """

    round: int
    recordings: int
    corrections: int
    guided: int
    live_recognised: float | None
    retrain_s: float | None
    candidate: str | None
    candidate_acc: float | None
    baseline_acc: float | None
    fresh_val: int
    fresh_after: tuple[float, float] | None
    activated: bool
    active: str
    new_operator: Scores
    original: Scores
    seconds: float = 0.0
    candidate_new_operator: Scores | None = None
    candidate_original: Scores | None = None
    retrain_rtf: float | None = None


@dataclass(frozen=True)
class LoopResult:
    """Every round of a simulated loop, and what it was run with."""

    config: dict[str, object]
    rounds: list[RoundReport] = field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        return {"config": self.config, "rounds": [asdict(r) for r in self.rounds]}


# -- the parts ----------------------------------------------------------------------------
def copy_store(src: Path, dst: Path) -> None:
    """A consistent copy of the store in ``src`` (SQLite's online backup, read-only on
    the source) as a new store in ``dst``."""
    from smi_console.data.schema import db_path
    from smi_console.data.store import Store

    Store.open(src, readonly=True).close()  # a clear error when there is no store
    dst.mkdir(parents=True, exist_ok=False)
    source = sqlite3.connect(f"file:{db_path(src)}?mode=ro", uri=True)
    try:
        target = sqlite3.connect(db_path(dst))
        try:
            source.backup(target)
        finally:
            target.close()
    finally:
        source.close()


def held_out_set(cfg: LoopConfig, out: Path, *, progress: bool = False) -> Path:
    """Generate the new operator's held-out test set (``test_per_class`` per class, both
    patches, its own seed) into ``out``."""
    from smi_console.data.generate import GenerateConfig, generate_dataset

    config = GenerateConfig(
        per_class=cfg.test_per_class,
        classes=cfg.classes,
        operators=(cfg.operator,),
        support=cfg.support,
        seed=cfg.seed + 7919,  # not the seed of any default dataset
    )
    generate_dataset(config, out, progress=progress)
    return out


def original_validation(model: Path, store: Path) -> list[int]:
    """Ids in ``store`` of the model's validation trajectories (by content, from its
    ``trained.json``); without that record, the store's stored split.

    Raises:
        StoreError: none of them is in the store.
    """
    from smi_console.data.split import stratified_split
    from smi_console.data.store import Store
    from smi_console.data.trained import read_trained, signal_key

    keys = read_trained(model, "val")
    with Store.open(store, readonly=True) as st:
        if keys is not None:
            ids = [r.id for r in st.records() if signal_key(r.signal_sha256) in keys]
        else:
            ids = stratified_split(st.records()).val
    if not ids:
        raise StoreError(
            f"none of the validation trajectories of {model} is in {store}: give the store "
            "the model was trained on"
        )
    return sorted(ids)


def score(model: Path, store: Path, ids: Sequence[int] | None = None) -> Scores:
    """The model in folder ``model`` on the trajectories ``ids`` of ``store`` (default all)."""
    from smi_console.classifier.checkpoint import load_model
    from smi_console.classifier.evaluate import evaluate_model
    from smi_console.classifier.trainer import load_sequences_for
    from smi_console.data.store import Store

    net, info = load_model(model)
    with Store.open(store, readonly=True) as st:
        chosen = list(ids) if ids is not None else [r.id for r in st.records()]
        arrays = st.arrays(chosen, classes=info.classes)
    seqs = load_sequences_for(info, arrays.X, arrays.y)
    m = evaluate_model(
        net,
        seqs,
        info.classes,
        [r.meta.action_step for r in arrays.records],
        onsets=[r.meta.onset_step for r in arrays.records],
    )
    return Scores(m.acc, m.ceiling, m.acc_after_action, m.acc_last, m.n_trajectories)


@contextmanager
def console(cfg: LoopConfig, work: Path) -> Iterator[ConsoleClient]:
    """A started console over the copy in ``work/data``, with the model active and the new
    operator as the simulated one; its API client."""
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig
    from smi_console.sources.spec import SourceSpec

    server = ServerConfig(
        port=0, viser=False, data_dir=work / "data", models_dir=work / "models", loop="process"
    )
    opts = ServeOptions(
        config=server,
        model=str(cfg.model),
        source=SourceSpec("sim", operator=cfg.operator),
        support=cfg.support,
    )
    c = build_console(opts)
    url = c.start()
    try:
        yield ConsoleClient(url, token=c.state.token)
    finally:
        c.stop()


class Person:
    """The person at the console: performs motions and judges what the console shows.

    Args:
        client: the console's API.
        rng: its choices (patch, order within ties).
    """

    def __init__(self, client: ConsoleClient, rng: np.random.Generator) -> None:
        self.client = client
        self.rng = rng

    def _time(self) -> float:
        return float(self.client.get("/api/status")["t"])

    def clock(self) -> tuple[float, float]:
        """The live loop's simulated time and this process's wall clock, together."""
        return self._time(), time.monotonic()

    def rest(self, seconds: float = REST_S) -> None:
        """Wait ``seconds`` of loop time (the hand parked)."""
        t0 = self._time()
        while self._time() - t0 < seconds:
            time.sleep(POLL_S)

    def perform(self, motion: str, patch: Literal["left", "right"], *, record: bool) -> bool:
        """Perform ``motion`` on ``patch`` for 3.75 s (``record``: as a guided recording);
        whether the console recognised it (see the module's assumption)."""
        side = 0 if patch == "left" else 1
        t0 = self._time()
        body = {"motion": motion, "patch": patch, "duration_s": HOLD_S, "operator": "default"}
        self.client.post("/api/inject", body)
        if record:
            self.client.post("/api/record", {"label": motion, "patch": patch})
        seen: list[bool] = []
        while True:
            s = self.client.get("/api/status")
            dt = float(s["t"]) - t0
            if dt >= HOLD_S + 2 * POLL_S:
                break
            if dt >= HOLD_S / 2 and s.get("pred") is not None:
                seen.append(s["pred"][side] == motion)
            time.sleep(POLL_S)
        if record:
            rec = self.client.wait(
                "/api/record", lambda r: bool(r and r["finished"]), timeout_s=30, what="recording"
            )
            if rec.get("error"):
                raise ConsoleAPIError(f"the recording of {motion} failed: {rec['error']}")
        self.rest()
        return bool(seen) and float(np.mean(seen)) >= RECOGNISED_SHARE

    def that_was_wrong(self, motion: str, patch: Literal["left", "right"]) -> None:
        """Store the last 3.75 s with the right label."""
        self.client.post("/api/record/wrong", {"label": motion, "patch": patch})

    def patch(self) -> Literal["left", "right"]:
        return "left" if self.rng.random() < 0.5 else "right"


def _plan(client: ConsoleClient, classes: Sequence[str]) -> list[str]:
    """``classes``, the console's suggestions among them first."""
    first = [item["class"] for item in client.get("/api/suggestions")["items"]]
    first = [c for c in first if c in classes]
    return [*first, *(c for c in classes if c not in first)]


def collect_round(
    person: Person, per_round: int, classes: Sequence[str] = CLASS_SLUGS
) -> tuple[int, int, float]:
    """Use, then record: ``(corrections, guided, share recognised)``."""
    plan = _plan(person.client, classes)
    failed: list[str] = []
    recognised = 0
    for motion in plan:
        patch = person.patch()
        if person.perform(motion, patch, record=False):
            recognised += 1
        else:
            person.that_was_wrong(motion, patch)
            failed.append(motion)
    corrections = min(len(failed), per_round)
    order = failed + [c for c in plan if c not in failed]
    guided = 0
    while corrections + guided < per_round:
        motion = order[guided % len(order)]
        person.perform(motion, person.patch(), record=True)
        guided += 1
    return corrections, guided, recognised / len(plan)


def retrain(client: ConsoleClient, cfg: LoopConfig) -> dict:
    """Start the console's retrain and wait for its end; the job's status.

    Raises:
        ConsoleAPIError: the retrain failed.
    """
    body: dict[str, object] = {
        "fine_tune": True,
        "replay": cfg.replay,
        "replay_each_epoch": cfg.replay_each_epoch,
    }
    if cfg.epochs is not None:
        body["epochs"] = cfg.epochs
    client.post("/api/train", body)
    job = client.wait(
        "/api/train",
        lambda j: j["state"] in ("done", "failed", "cancelled"),
        timeout_s=3600,
        every_s=1.0,
        what="the retrain's end",
    )
    if job["state"] != "done":
        raise ConsoleAPIError(
            f"the retrain {job.get('version')} {job['state']}: {job.get('error')}"
        )
    return job


def activate(client: ConsoleClient, version: str) -> None:
    """Activate ``version`` and wait until the live loop runs it."""
    client.post(f"/api/models/{version}/activate")
    client.wait(
        "/api/status",
        lambda s: s.get("model") == version,
        timeout_s=120,
        what=f"the live loop running {version}",
    )


def _active(client: ConsoleClient) -> tuple[str, Path]:
    models = client.get("/api/models")
    return models["active"], _path(models, models["active"])


def _path(models: dict, version: str) -> Path:
    """The folder of the registered model ``version`` in a ``GET /api/models`` answer."""
    entry = next(v for v in models["items"] if v["version"] == version)
    return Path(entry["path"])


def _count(store: Path, operator: str) -> int:
    from smi_console.data.store import Store
    from smi_console.sim.operators import operator_name

    name = operator_name(operator)
    with Store.open(store, readonly=True) as st:
        return sum(1 for r in st.records() if r.meta.operator == name)


def simulate_loop(cfg: LoopConfig, *, say: Callable[[str], None] = print) -> LoopResult:
    """Run the loop (the module's steps); every round's report."""
    from smi_console.sim.operators import get_operator

    get_operator(cfg.operator)  # a bad name or file: one line before anything starts
    tmp = cfg.work is None
    work = Path(tempfile.mkdtemp(prefix="smi-loop-")) if tmp else Path(cfg.work)
    work.mkdir(parents=True, exist_ok=True)
    try:
        return _simulate(cfg, work, say)
    finally:
        if tmp:
            shutil.rmtree(work, ignore_errors=True)


def _simulate(cfg: LoopConfig, work: Path, say: Callable[[str], None]) -> LoopResult:
    data = work / "data"
    copy_store(cfg.data, data)
    orig_ids = original_validation(cfg.model, data)
    if cfg.test_data is not None:
        test = cfg.test_data
    else:
        say(f"held-out set: {cfg.test_per_class} per class of {cfg.operator} ...")
        test = held_out_set(cfg, work / "test")
    result = LoopResult(
        config={k: str(v) if isinstance(v, Path) else v for k, v in asdict(cfg).items()}
        | {"original_validation": len(orig_ids)}
    )
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 18]))
    with console(cfg, work) as client:
        person = Person(client, rng)
        version, path = _active(client)
        first = RoundReport(
            0, _count(data, cfg.operator), 0, 0, None, None, None, None, None, 0, None, False, version,
            score(path, test), score(path, data, orig_ids),
        )  # fmt: skip
        result.rounds.append(first)
        say(_line(first))
        person.rest(HOLD_S)  # "that was wrong" needs 3.75 s of history
        for r in range(1, cfg.rounds + 1):
            t0 = time.monotonic()
            corrections, guided, share = collect_round(person, cfg.per_round, cfg.classes)
            sim0, wall0 = person.clock()
            job = retrain(client, cfg)
            sim1, wall1 = person.clock()
            new_acc = job["metrics"].get("acc")
            base_acc = (job.get("current") or {}).get("metrics", {}).get("acc")
            verdict = job["metrics"].get("comparison") or {}
            fresh = verdict.get("fresh")
            better = bool(verdict.get("better"))
            if better:
                activate(client, job["version"])
            models = client.get("/api/models")
            cand = _path(models, job["version"])
            cand_test, cand_orig = score(cand, test), score(cand, data, orig_ids)
            last = result.rounds[-1]  # kept out: the active model, and its scores, stay
            report = RoundReport(
                round=r,
                recordings=_count(data, cfg.operator),
                corrections=corrections,
                guided=guided,
                live_recognised=share,
                retrain_s=float(job["finished"] - job["started"]),
                candidate=job["version"],
                candidate_acc=new_acc,
                baseline_acc=base_acc,
                fresh_val=0 if fresh is None else int(fresh["n_val"]),
                fresh_after=None
                if fresh is None
                else (fresh["current"]["acc_after_action"], fresh["new"]["acc_after_action"]),
                activated=better,
                active=models["active"],
                new_operator=cand_test if better else last.new_operator,
                original=cand_orig if better else last.original,
                seconds=time.monotonic() - t0,
                candidate_new_operator=cand_test,
                candidate_original=cand_orig,
                retrain_rtf=(sim1 - sim0) / max(wall1 - wall0, 1e-9),
            )
            result.rounds.append(report)
            say(_line(report))
    return result


def _line(r: RoundReport) -> str:
    def pct(v: float) -> str:
        return f"{100 * v:.1f}"

    head = f"round {r.round}: {r.recordings} recordings"
    if r.round:
        head += (
            f" (+{r.corrections} corrections, +{r.guided} guided; live recognised "
            f"{pct(r.live_recognised or 0)} %), retrain {r.retrain_s:.0f} s"
            + ("" if r.retrain_rtf is None else f" (live loop RTF {r.retrain_rtf:.3f})")
            + ", "
            f"{r.candidate} {'activated' if r.activated else 'kept out'}"
        )
        c = r.candidate_new_operator
        if c is not None and not r.activated:
            head += f" (it read the new operator at {pct(c.acc_after_action)} % after the action)"
    return (
        f"{head}; new operator after-action {pct(r.new_operator.acc_after_action)} % "
        f"(eq. 11 {pct(r.new_operator.acc)}, last {pct(r.new_operator.acc_last)}); original "
        f"after-action {pct(r.original.acc_after_action)} % (eq. 11 {pct(r.original.acc)})"
    )
