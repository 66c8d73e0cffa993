"""Named operator profiles: hands and habits of the people who perform the motions.

A profile fixes what belongs to a person (hand size, how hard and how fast they press,
when they start, where they put their hand, how much they tremble, which hand they
favour); :meth:`Operator.draw` adds the trial-to-trial variation of one trajectory from a
seeded generator. A person's two hands are not mirror images (:class:`OffHand`). Having
distinct named operators lets cross-operator generalisation be measured (train on three,
test on the fourth). A lab's own operators live in TOML files
(:mod:`smi_console.sim.operator_file`): wherever an operator name is taken, the path of
such a file (ending in ``.toml``) is too.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from smi_console.errors import ConfigError, UnknownNameError
from smi_console.sim.hand import HandProfile
from smi_console.skin.firmware import G0
from smi_console.skin.frame import Side

# Physiological tremor of the hand (Wade, Gresty & Findley 1982, "A normative study of
# postural tremor of the hand", Arch Neurol 39:358-362; 97 healthy subjects): peak
# acceleration at the dominant frequency 0.0015-0.035 g (modal 0.01 g), dominant frequency
# about 7 Hz below age 70, varying over a range of about 2.5 Hz within a person.
TREMOR_FREQ_RANGE_HZ = 2.5
# Slow drift of a hand held still (below 2 Hz): eye surgeons holding an instrument still
# showed 49 um rms of motion in all, almost all of it below 2 Hz (Riviere, Rader & Khosla
# 1997, "Characteristics of hand motion of eye surgeons", IEEE EMBS). ASSUMPTION: 40 um
# rms per axis for a hand resting on a patch.
DRIFT_RMS_M = 40e-6


def tremor_rms_m(peak_g: float, freq_hz: float) -> float:
    """Rms displacement (m) of a sinusoidal tremor of ``peak_g`` peak acceleration."""
    return peak_g * G0 / (2.0 * np.pi * freq_hz) ** 2 / np.sqrt(2.0)


@dataclass(frozen=True)
class OffHand:
    """How a person's other hand differs from their dominant one (the left hand of a
    right-hander performs on the left patch).

    Attributes:
        force: ratio of the pressing force. The dominant hand's grip is about 10 %
            stronger (Petersen et al. 1989, "Grip strength and hand dominance: challenging
            the 10 % rule", Am J Occup Ther 43:444-447); ASSUMPTION: an operator's chosen
            pressing force scales with strength.
        speed: ratio of the speed factor (ASSUMPTION: the other hand is a little slower,
            as in peg-moving tasks).
        spread: ratio of the trial-to-trial placement scatter (ASSUMPTION: less precise).
        offset: ``(2,)`` habitual placement of that hand relative to the mirror image of
            the dominant hand's (m, canonical frame; ASSUMPTION: a few millimetres).
        yaw: habitual rotation relative to the mirror image (rad; ASSUMPTION).
    """

    force: float = 0.9
    speed: float = 0.95
    spread: float = 1.25
    offset: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0


SAME_HAND = OffHand(force=1.0, speed=1.0, spread=1.0)  # the dominant hand: the profile as is


@dataclass(frozen=True)
class MotionParams:
    """The free parameters of one performance of a motion (drawn per trajectory).

    Attributes:
        force: target normal force of force-controlled phases (N).
        speed: time scale of the program (> 1 is faster).
        offset: ``(2,)`` placement of the hand on the patch, canonical patch frame (m).
        yaw: rotation of the whole hand about the patch normal (rad).
        amplitude: scale of shear, tilt and twist amplitudes (1 = nominal).
        hover: hover height of approaches and no-touch (m).
        tremor: tremor amplitude (m, rms of the position jitter at ``tremor_hz``).
        tremor_hz: dominant tremor frequency of this trial (Hz).
        phase: a number in [0, 1) that programs use for discrete choices (e.g. which
            no-touch variant), so the choice comes from the same seeded draw.
    """

    force: float = 12.0
    speed: float = 1.0
    offset: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0
    amplitude: float = 1.0
    hover: float = 0.04
    tremor: float = tremor_rms_m(0.01, 7.0)  # Wade et al.'s modal 0.01 g at 7 Hz: 36 um
    tremor_hz: float = 7.0
    phase: float = 0.0


@dataclass(frozen=True)
class Operator:
    """One person's hand and style; the means around which trajectories vary.

    Attributes:
        name: profile name stored with each trajectory.
        hand: hand geometry (compile-time, fixed per operator).
        force: mean pressing force (N).
        force_spread: relative spread of the force between trials.
        speed: mean speed factor (> 1 is faster than nominal).
        onset: ``(min, max)`` seconds the prior motion runs before the operator changes to
            the target (trick 2). The paper counts every step of its trajectories and
            reaches over 95 %, so prior, change and recognition fit in about 5 % of 375
            steps: the onsets of the built-in operators lie in 0-0.2 s (an assumption per
            person: who reacts sooner or later to the cue).
        offset: ``(2,)`` habitual hand placement on the patch (m, canonical frame).
        placement_spread: trial-to-trial placement scatter (m, per axis).
        yaw: habitual hand rotation about the normal (rad).
        amplitude: habitual size of shear/tilt/twist (1 = nominal).
        tremor_g: peak acceleration of the hand's physiological tremor (g; within the
            0.0015-0.035 g of Wade et al. 1982, see :data:`TREMOR_FREQ_RANGE_HZ`).
        tremor_hz: the person's dominant tremor frequency (Hz; about 7 Hz, Wade et al.).
        dominant: the hand the person favours (its patch gets the profile as given).
        off_hand: how the other hand differs (:class:`OffHand`).
    """

    name: str
    hand: HandProfile = field(default_factory=HandProfile)
    force: float = 12.0
    force_spread: float = 0.2
    speed: float = 1.0
    onset: tuple[float, float] = (0.0, 0.15)
    offset: tuple[float, float] = (0.0, 0.0)
    placement_spread: float = 0.006
    yaw: float = 0.0
    amplitude: float = 1.0
    tremor_g: float = 0.01
    tremor_hz: float = 7.0
    dominant: Side = "right"
    off_hand: OffHand = field(default_factory=OffHand)

    def __post_init__(self) -> None:
        if self.force <= 0 or self.speed <= 0 or self.amplitude <= 0:
            raise ConfigError(f"operator {self.name!r}: force, speed, amplitude must be > 0")
        if not 0.0 <= self.onset[0] <= self.onset[1] <= 3.0:
            raise ConfigError(f"operator {self.name!r}: onset must be (min, max) within [0, 3] s")

    def draw(self, rng: np.random.Generator, side: Side | None = None) -> MotionParams:
        """Parameters of one trial: the profile's habits plus random variation.

        Args:
            rng: the trial's generator (the same draws whichever the side).
            side: the patch the hand works on; the hand that is not :attr:`dominant`
                gets :attr:`off_hand`'s differences. ``None``: the dominant hand.
        """
        other = side is not None and side != self.dominant
        hand = self.off_hand if other else SAME_HAND
        z = rng.normal(0.0, 1.0, 2)
        off = np.asarray(self.offset) + np.asarray(hand.offset)
        off = off + z * self.placement_spread * hand.spread
        freq = self.tremor_hz + rng.uniform(-0.5, 0.5) * TREMOR_FREQ_RANGE_HZ
        peak_g = self.tremor_g * np.exp(rng.normal(0.0, 0.25))
        return MotionParams(
            force=float(self.force * hand.force * np.exp(rng.normal(0.0, self.force_spread))),
            speed=float(self.speed * hand.speed * np.exp(rng.normal(0.0, 0.12))),
            offset=(float(off[0]), float(off[1])),
            yaw=float(self.yaw + hand.yaw + rng.normal(0.0, 0.06)),
            amplitude=float(self.amplitude * np.exp(rng.normal(0.0, 0.15))),
            hover=float(rng.uniform(0.025, 0.06)),
            tremor=float(tremor_rms_m(peak_g, freq)),
            tremor_hz=float(freq),
            phase=float(rng.uniform()),
        )

    def onset_steps(self, rng: np.random.Generator, rate_hz: float = 100.0) -> int:
        """Frames the prior motion runs before the target starts, drawn from ``onset``."""
        return int(round(rng.uniform(*self.onset) * rate_hz))


OPERATORS: dict[str, Operator] = {
    op.name: op
    for op in (
        Operator(
            "alice",
            force=12.0,
            speed=1.0,
            onset=(0.0, 0.15),
            tremor_hz=7.5,
            off_hand=OffHand(offset=(-0.002, 0.003), yaw=-0.03),
        ),
        Operator(
            "bruno",
            hand=HandProfile(
                palm_length=0.105,
                palm_width=0.094,
                palm_thickness=0.027,
                finger_lengths=(0.082, 0.091, 0.086, 0.068),
                thumb_length=0.069,
                finger_radius=0.0095,
                palm_mass=0.40,
                finger_kp=3.2,
            ),
            force=18.0,
            speed=0.85,
            onset=(0.05, 0.2),
            offset=(0.006, -0.004),
            amplitude=1.2,
            tremor_g=0.007,
            tremor_hz=6.5,
            off_hand=OffHand(force=0.88, offset=(0.003, 0.002), yaw=0.03),
        ),
        Operator(
            "chen",
            hand=HandProfile(
                palm_length=0.086,
                palm_width=0.077,
                palm_thickness=0.022,
                finger_lengths=(0.067, 0.075, 0.071, 0.056),
                thumb_length=0.056,
                finger_radius=0.0078,
                palm_mass=0.27,
                finger_kp=2.0,
            ),
            force=8.0,
            speed=1.25,
            onset=(0.0, 0.1),
            offset=(-0.005, 0.006),
            yaw=0.08,
            amplitude=0.85,
            tremor_g=0.012,
            tremor_hz=8.0,
            off_hand=OffHand(force=0.93, speed=0.92, offset=(-0.002, -0.004), yaw=-0.04),
        ),
        Operator(
            "dana",
            hand=HandProfile(
                palm_length=0.098,
                palm_width=0.088,
                palm_thickness=0.025,
                finger_lengths=(0.076, 0.086, 0.080, 0.064),
                thumb_length=0.064,
                finger_kp=2.6,
            ),
            force=14.0,
            speed=1.1,
            onset=(0.03, 0.18),
            offset=(0.002, 0.008),
            yaw=-0.1,
            amplitude=1.0,
            tremor_g=0.02,
            tremor_hz=7.0,
            placement_spread=0.009,
            dominant="left",
            off_hand=OffHand(force=0.9, spread=1.4, offset=(0.004, -0.003), yaw=0.05),
        ),
    )
}
OPERATOR_NAMES: tuple[str, ...] = tuple(OPERATORS)


def get_operator(name: str) -> Operator:
    """The named built-in profile, or the profile in an operator file (``name`` ends in
    ``.toml``; :mod:`smi_console.sim.operator_file`, docs/operators.md).

    Raises:
        UnknownNameError: not a built-in name (the message lists the valid ones).
        ConfigError: the file is missing, malformed or invalid (one line that says why).
    """
    from smi_console.sim.operator_file import is_operator_file, load_operator_file

    if is_operator_file(name):
        return load_operator_file(name)
    if name not in OPERATORS:
        raise UnknownNameError("operator", name, (*OPERATOR_NAMES, "PATH.toml"))
    return OPERATORS[name]


def operator_name(spec: str) -> str:
    """The name a trajectory stores for an operator spec (a built-in name is its own; a
    file's operator is named by its ``name`` key or its stem)."""
    return spec if spec in OPERATORS else get_operator(spec).name


def check_operators(specs: Iterable[str]) -> tuple[str, ...]:
    """Validate operator specs (built-in names or ``.toml`` paths); returns them as given.

    Raises:
        ConfigError: two specs give different profiles of the same name (the dataset
            could not tell their trajectories apart).
    """
    specs = tuple(specs)
    seen: dict[str, tuple[str, Operator]] = {}
    for spec in specs:
        op = get_operator(spec)
        first, known = seen.setdefault(op.name, (spec, op))
        if known != op:
            raise ConfigError(
                f"operators {first!r} and {spec!r} are both named {op.name!r} but differ; the "
                "dataset stores operators by name, so give each file a name of its own"
            )
    return specs


def parse_operators(spec: str | None) -> tuple[str, ...]:
    """``"alice,chen"`` or ``"alice,lab/erin.toml"`` → validated specs (built-in names or
    paths of operator files, as given); ``None`` means all built-in profiles."""
    if spec is None:
        return OPERATOR_NAMES
    names = tuple(s.strip() for s in spec.split(",") if s.strip())
    if not names:
        raise UnknownNameError("operator", spec, (*OPERATOR_NAMES, "PATH.toml"))
    return check_operators(names)
