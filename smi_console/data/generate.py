"""Dataset generation: simulated operators perform the 17 motions on both patch geometries.

Every trajectory is ``T = 375`` frames at 100 Hz of one patch, with one label:

* **Trick 1** (both patches): trajectories alternate between the left and the right
  patch geometry (bench scenes with ``side="left"``/``"right"``), each stored in the
  mirrored cell order its readout produces, so one classifier serves both patches.
* **Trick 2** (start mid-motion): a trajectory starts in the middle of a randomly chosen
  *other* motion, from which the operator goes straight into the target motion (paper,
  section II-D); the label is the target. By default the prior lasts the operator's
  onset, 0-0.2 s (:attr:`~smi_console.sim.operators.Operator.onset`);
  ``GenerateConfig.prior_seconds`` gives every operator a longer one instead. The
  metadata keeps ``onset_step`` (the operator leaves the prior), ``action_step`` (the
  target's distinguishing action begins; see
  :attr:`~smi_console.sim.performance.Schedule.action_frame`) and ``prior_label``.

Each trajectory has its own seed derived from ``(seed, job index)``
(:class:`numpy.random.SeedSequence`), and workers rebuild nothing that depends on which
process runs a job, so a seed gives the same bytes for any number of workers.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from smi_console.classes import CLASS_SLUGS, parse_classes
from smi_console.data.meta import SUPPORTS, Support, TrajectoryMeta
from smi_console.errors import ConfigError, SimulationError, check_choice
from smi_console.skin.frame import SIDES, TRAJECTORY_STEPS, Side

if TYPE_CHECKING:
    from smi_console.sim.performance import Schedule

log = logging.getLogger(__name__)

PAPER_TOTAL = 1038  # trajectories in the paper's dataset (section II-D)
MAX_ATTEMPTS = 3  # simulations of one job before generation gives up


@dataclass(frozen=True)
class GenerateConfig:
    """What to generate.

    Attributes:
        per_class: trajectories per class; ``None`` = the paper's scale: 1038 in all,
            balanced over the 17 classes (61 or 62 each), or 61 each for a subset.
        classes: class slugs to generate.
        support: patch support of every trajectory.
        operators: operator profiles, used in turn within each class: built-in names or
            paths of operator files (``.toml``); trajectories store the profile's name.
        sides: patch geometries, used in turn within each class (trick 1).
        prior_probability: share of trajectories that start mid-way through another
            motion (trick 2); the paper does it for all.
        prior_seconds: ``(min, max)`` seconds the prior runs before the onset, for every
            operator; ``None`` = each operator's own onset range (the default protocol).
        seed: master seed.
        workers: worker processes (1 = run in this process).
        timestep: physics step (s).
        steps: frames per trajectory.
        warmup: unrecorded frames before frame 0 (lets a mid-motion start settle).
    """

    per_class: int | None = None
    classes: tuple[str, ...] = CLASS_SLUGS
    support: Support = "elastomer"
    operators: tuple[str, ...] = ("alice", "bruno", "chen", "dana")
    sides: tuple[Side, ...] = SIDES
    prior_probability: float = 1.0
    prior_seconds: tuple[float, float] | None = None
    seed: int = 0
    workers: int = 2
    timestep: float = 0.001
    steps: int = TRAJECTORY_STEPS
    warmup: int = 40

    def __post_init__(self) -> None:
        from smi_console.sim.operators import check_operators

        parse_classes(self.classes)
        check_choice("support", self.support, SUPPORTS)
        for side in self.sides:
            check_choice("patch side", side, SIDES)
        check_operators(self.operators)
        if not self.classes or not self.operators or not self.sides:
            raise ConfigError("give at least one class, one operator and one patch side")
        if self.per_class is not None and self.per_class < 1:
            raise ConfigError(
                f"per_class must be >= 1 (or None for the paper's scale), got {self.per_class}"
            )
        if not 0.0 <= self.prior_probability <= 1.0:
            raise ConfigError("prior_probability must lie in [0, 1]")
        if self.prior_seconds is not None:
            lo, hi = self.prior_seconds
            if not 0.0 <= lo <= hi <= self.steps / 100.0:
                raise ConfigError(
                    f"prior_seconds must be (min, max) with 0 <= min <= max <= "
                    f"{self.steps / 100.0:g} s, got {self.prior_seconds}"
                )
        if self.seed < 0:
            raise ConfigError(f"seed must be a non-negative integer, got {self.seed}")
        if self.workers < 1 or self.steps < 1 or self.warmup < 0:
            raise ConfigError("workers and steps must be >= 1, warmup >= 0")

    def class_counts(self) -> dict[str, int]:
        """Trajectories per class: ``per_class`` each, or the paper's total balanced."""
        n = len(self.classes)
        if self.per_class is not None:
            return {c: self.per_class for c in self.classes}
        if set(self.classes) != set(CLASS_SLUGS):  # a subset: the paper's count per class
            return {c: PAPER_TOTAL // len(CLASS_SLUGS) for c in self.classes}
        base, extra = divmod(PAPER_TOTAL, n)
        return {c: base + (i < extra) for i, c in enumerate(self.classes)}


def parse_seconds_range(spec: str | None) -> tuple[float, float] | None:
    """``"0.2-1.5"`` → ``(0.2, 1.5)``; ``None`` stays ``None``; a bad spec says the form."""
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in spec.split("-"))
    except ValueError:
        raise ConfigError(f"expected MIN-MAX seconds such as 0.2-1.5, got {spec!r}") from None
    return (lo, hi)


@dataclass(frozen=True)
class Job:
    """One trajectory to generate; everything else follows from ``seed``."""

    index: int
    label: str
    side: Side
    operator: str  # a built-in name or an operator file's path (GenerateConfig.operators)
    seed: int


def plan_jobs(config: GenerateConfig) -> list[Job]:
    """The trajectories of ``config`` in generation (and storage) order.

    Classes are interleaved (round-robin), so a partial run stays balanced; within a
    class, sides and operators rotate so both are balanced too.
    """
    counts = config.class_counts()
    jobs: list[Job] = []
    root = np.random.SeedSequence(config.seed)
    k = 0
    for j in range(max(counts.values())):
        for ci, label in enumerate(config.classes):
            if j >= counts[label]:
                continue
            side = config.sides[(j + ci) % len(config.sides)]
            op = config.operators[(j // len(config.sides) + ci) % len(config.operators)]
            seed = int(np.random.SeedSequence([root.entropy, k]).generate_state(1)[0])
            jobs.append(Job(k, label, side, op, seed))
            k += 1
    return jobs


_SCENES: dict[tuple, Any] = {}  # per process: (side, support, operator, timestep) -> Performer


def _performer(side: Side, support: str, operator: str, timestep: float):  # noqa: ANN202
    from smi_console.sim.operators import get_operator
    from smi_console.sim.performer import Performer, performer_scene
    from smi_console.sim.scene import SceneConfig

    key = (side, support, operator, timestep)
    if key not in _SCENES:
        cfg = SceneConfig(kind="bench", support=support, side=side, timestep=timestep)  # type: ignore[arg-type]
        scene = performer_scene(cfg, get_operator(operator).hand)
        _SCENES[key] = Performer(scene, side)
    return _SCENES[key]


def run_job(
    job: Job, config: GenerateConfig, performer: Any | None = None
) -> tuple[np.ndarray, TrajectoryMeta]:
    """Simulate one trajectory: ``(steps, 301)`` float32 signals and their metadata.

    Args:
        job: what to simulate.
        config: the generation settings.
        performer: a :class:`~smi_console.sim.performer.Performer` for ``job.side`` to use
            instead of this process's cached bench scene (benchmarks swap the scene).
    """
    if performer is None:
        performer = _performer(job.side, config.support, job.operator, config.timestep)
    for attempt in range(MAX_ATTEMPTS):
        # A retry (after MuJoCo reported an instability) draws a new trial from a seed
        # derived from the job's, so the result still depends only on the job.
        seed = job.seed if attempt == 0 else _derived_seed(job.seed, attempt)
        try:
            return _simulate(job, seed, attempt, config, performer)
        except SimulationError as exc:
            error = exc
            log.warning(
                "job %d (%s, %s, %s) attempt %d of %d: %s; retrying from a derived seed",
                job.index,
                job.label,
                job.side,
                job.operator,
                attempt + 1,
                MAX_ATTEMPTS,
                exc,
            )
    raise SimulationError(f"job {job.index} ({job.label}) failed {MAX_ATTEMPTS} times: {error}")


def _not_yet_stored(jobs: Sequence[Job], config: GenerateConfig, store: Any) -> list[Job]:
    """The jobs whose trajectory the store does not hold yet (deleted ones count as held).

    A generated trajectory is known by its seed (the job's, or a retry's derived one), its
    class, side, operator and support: the same job always makes the same trajectory.
    """
    from smi_console.sim.operators import operator_name

    held = {
        (r.meta.seed, r.label, r.side, r.meta.operator, r.meta.support)
        for r in store.records(include_deleted=True)
        if r.meta.source == "sim"
    }
    out = []
    for job in jobs:
        seeds = [job.seed] + [_derived_seed(job.seed, a) for a in range(1, MAX_ATTEMPTS)]
        op = operator_name(job.operator)
        if not any((s, job.label, job.side, op, config.support) in held for s in seeds):
            out.append(job)
    return out


def _derived_seed(seed: int, attempt: int) -> int:
    return int(np.random.SeedSequence([seed, attempt]).generate_state(1)[0])


def draw_schedule(
    job: Job, config: GenerateConfig, seed: int | None = None
) -> tuple[Schedule, int, np.random.Generator]:
    """What job ``job`` performs, drawn from its seed (no physics): the schedule, the
    sensor-noise seed, and the generator the performance goes on drawing from.

    Cheap, so the data's ceiling of a whole job plan can be known before simulating it.
    """
    from smi_console.sim.motions import get_motion
    from smi_console.sim.operators import get_operator
    from smi_console.sim.performance import SAME_GRIP_S, Schedule, change_seconds

    rng = np.random.default_rng(job.seed if seed is None else seed)
    op = get_operator(job.operator)
    params = op.draw(rng, job.side)
    prior, prior_params, prior_start, onset = None, None, 0.0, 0
    change = SAME_GRIP_S
    if rng.uniform() < config.prior_probability:
        others = [c for c in CLASS_SLUGS if c != job.label]
        prior = others[int(rng.integers(len(others)))]
        prior_params = op.draw(rng, job.side)
        prior_start = float(rng.uniform(*get_motion(prior).middle))
        if config.prior_seconds is None:
            onset = op.onset_steps(rng)
        else:
            onset = int(round(rng.uniform(*config.prior_seconds) * 100))
        onset = min(onset, config.steps - 1)
        change = change_seconds(prior, job.label)
    transition = float(rng.uniform(*change))
    noise_seed = int(rng.integers(2**31))
    schedule = Schedule(job.label, params, prior, prior_params, prior_start, onset, transition)
    return schedule, noise_seed, rng


def _simulate(
    job: Job, seed: int, attempt: int, config: GenerateConfig, performer: Any
) -> tuple[np.ndarray, TrajectoryMeta]:
    from smi_console.sim.operators import operator_name

    schedule, noise_seed, rng = draw_schedule(job, config, seed)
    prior, params, onset = schedule.prior, schedule.params, schedule.onset
    performer.scene.reset(seed=noise_seed)
    signals = performer.perform(schedule, rng, steps=config.steps, warmup=config.warmup)
    meta = TrajectoryMeta(
        label=job.label,
        side=job.side,
        support=config.support,
        operator=operator_name(job.operator),  # a file's profile by its name, not its path
        source="sim",
        seed=seed,
        onset_step=onset,  # 0 without a prior
        action_step=min(schedule.action_frame, config.steps - 1),
        prior_label=prior,
        tags=("trick2",) if prior else (),
        params={
            **{k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(params).items()},
            "prior_start": schedule.prior_start,
            "transition": schedule.transition,
            "noise_seed": noise_seed,
            "timestep": config.timestep,
            "job": job.index,
            "attempt": attempt,
        },
    )
    return signals, meta


def _run_indexed(args: tuple[Job, GenerateConfig]) -> tuple[np.ndarray, TrajectoryMeta]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return run_job(*args)


def iter_generate(
    config: GenerateConfig, jobs: Sequence[Job] | None = None
) -> Iterator[tuple[np.ndarray, TrajectoryMeta]]:
    """Yield ``(signals, meta)`` in job order, computed by ``config.workers`` processes."""
    jobs = plan_jobs(config) if jobs is None else list(jobs)
    if config.workers == 1 or len(jobs) <= 1:
        for job in jobs:
            yield run_job(job, config)
        return
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # MuJoCo state never crosses a fork
    with ctx.Pool(min(config.workers, len(jobs))) as pool:
        yield from pool.imap(_run_indexed, [(j, config) for j in jobs], chunksize=1)


@dataclass(frozen=True)
class GenerateSummary:
    """What a :func:`generate_dataset` run wrote.

    Attributes:
        ids: store ids of the new trajectories, in job order.
        retried: job indices whose first simulation was unstable (MuJoCo warning) and
            that were simulated again from a derived seed (``params["attempt"] > 0``).
        simulations: simulations run in all (trajectories plus retries).
        seconds: wall time of the run (s).
        skipped: planned trajectories already in the store (a rerun after a crash
            generates only the missing ones).
    """

    ids: tuple[int, ...]
    retried: tuple[int, ...]
    simulations: int
    seconds: float
    skipped: int = 0

    def __str__(self) -> str:
        n = len(self.ids)
        rate = n / self.seconds if self.seconds > 0 else float("nan")
        text = f"{n} trajectories in {self.seconds:.1f} s ({rate:.2f} traj/s), "
        text += f"{len(self.retried)} retried after a MuJoCo instability"
        if self.skipped:
            text += f", {self.skipped} skipped (already in the store)"
        if self.retried:
            shown = ", ".join(str(j) for j in self.retried[:10])
            text += f" (jobs {shown}{', ...' if len(self.retried) > 10 else ''})"
        return text


def generate_dataset(
    config: GenerateConfig,
    out: str | os.PathLike[str],
    *,
    batch: int = 16,
    progress: bool = True,
) -> GenerateSummary:
    """Generate ``config`` into the store at ``out`` (created if needed); what was written.

    Trajectories are committed in batches of ``batch`` (each batch atomically), in job
    order, so an interrupted run keeps every finished batch. A job whose simulation
    MuJoCo reports unstable is run again from a derived seed (logged as a warning); the
    summary counts those.
    """
    import time

    from tqdm import tqdm

    from smi_console.data.store import Store

    t0 = time.perf_counter()
    ids: list[int] = []
    retried: list[int] = []
    simulations = 0
    pending: list[tuple[np.ndarray, TrajectoryMeta]] = []
    with Store.create(Path(out), exist_ok=True, steps=config.steps) as store:
        planned = plan_jobs(config)
        jobs = _not_yet_stored(planned, config, store)
        if len(jobs) < len(planned):
            log.warning(
                "generate: %d of the %d planned trajectories are already in %s (same seed, "
                "class, side, operator and support): skipped",
                len(planned) - len(jobs),
                len(planned),
                out,
            )
        bar = tqdm(total=len(jobs), unit="traj", disable=not progress, desc="generate")
        for job, item in zip(jobs, iter_generate(config, jobs), strict=True):
            attempt = int(item[1].params.get("attempt", 0))
            simulations += attempt + 1
            if attempt:
                retried.append(job.index)
                bar.set_postfix(retried=len(retried))
            pending.append(item)
            bar.update(1)
            if len(pending) >= batch:
                ids += store.append_many(pending)
                pending = []
        if pending:
            ids += store.append_many(pending)
        bar.close()
    summary = GenerateSummary(
        tuple(ids), tuple(retried), simulations, time.perf_counter() - t0, len(planned) - len(jobs)
    )
    if retried:
        log.warning("generate: %s", summary)
    return summary


def generate(
    config: GenerateConfig,
    out: str | os.PathLike[str],
    *,
    batch: int = 16,
    progress: bool = True,
) -> list[int]:
    """Generate ``config`` into the store at ``out``; the new ids.

    :func:`generate_dataset` with its summary printed to stderr when ``progress`` is on
    (retries are always logged as warnings).
    """
    summary = generate_dataset(config, out, batch=batch, progress=progress)
    if progress:
        print(f"generate: {summary}", file=sys.stderr)
    return list(summary.ids)
