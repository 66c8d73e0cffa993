import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS, class_index
from smi_console.control.force import K_F_USED, force_magnitude
from smi_console.control.mapping import (
    COMMAND_NAMES,
    DEFAULT_MAPPING_PATH,
    Mapper,
    MappingConfig,
    map_command,
    shape_commands,
)
from smi_console.errors import ConfigError, UnknownNameError

CFG = MappingConfig.load()


def onehot(slug: str) -> np.ndarray:
    p = np.zeros(len(CLASS_SLUGS))
    p[class_index(slug)] = 1.0
    return p


def test_default_file_loads_with_eight_commands_at_20_hz_over_5_steps():
    assert CFG.rate_hz == 20.0 and CFG.window == 5 and CFG.steps_per_command == 5
    assert len(CFG.positive) == len(COMMAND_NAMES) == 8
    # every moving class drives exactly one command
    used = sorted(CFG.positive + CFG.negative)
    assert used == sorted(s for s in CLASS_SLUGS if s != "no-touch")


@pytest.mark.parametrize("i", range(8))
def test_each_positive_class_drives_its_command_positive_and_the_negative_one_negative(i):
    f = 8.0
    up = map_command(onehot(CFG.positive[i]), f, "right", CFG)
    down = map_command(onehot(CFG.negative[i]), f, "right", CFG)
    expected = min(CFG.gains[i] * f - CFG.deadzones[i], CFG.saturations[i])
    below = min(CFG.negative_gains[i] * f - CFG.negative_deadzones[i], CFG.saturations[i])
    assert up[i] == pytest.approx(expected)
    assert down[i] == pytest.approx(-below)
    others = np.delete(np.arange(8), i)
    assert np.all(up[others] == 0) and np.all(down[others] == 0)


def test_no_touch_gives_no_command():
    assert np.all(map_command(onehot("no-touch"), 20.0, "right", CFG) == 0)


def test_command_grows_linearly_with_the_pseudo_force_until_saturation():
    p = onehot("torque-right")
    a1 = map_command(p, 2.0, "right", CFG)[0] + CFG.deadzones[0]
    a2 = map_command(p, 4.0, "right", CFG)[0] + CFG.deadzones[0]
    assert a2 == pytest.approx(2 * a1)
    assert map_command(p, 1e4, "right", CFG)[0] == pytest.approx(CFG.saturations[0])
    assert map_command(p, 0.0, "right", CFG)[0] == 0.0


def test_the_force_cap_limits_what_another_motions_force_can_drive():
    wx = COMMAND_NAMES.index("wx")
    cap = CFG.force_caps[wx]
    assert cap == 8.0
    # a push at 21 N with a residual 10 % on grab-right: the grab command sees at most cap
    p = 0.9 * onehot("push") + 0.1 * onehot("grab-right")
    a = map_command(p, 21.0, "right", CFG)
    assert a[wx] == pytest.approx(CFG.gains[wx] * cap * 0.1 - CFG.deadzones[wx])
    assert a[wx] == pytest.approx(map_command(p, cap, "right", CFG)[wx])
    uncapped = MappingConfig(**{**CFG.__dict__, "force_caps": ()})
    assert map_command(p, 21.0, "right", uncapped)[wx] > 2 * a[wx]
    # below the cap, eq. 9 unchanged; the wheel has no cap
    assert map_command(p, 4.0, "right", CFG)[wx] == pytest.approx(
        map_command(p, 4.0, "right", uncapped)[wx]
    )
    assert np.isinf(CFG.caps[COMMAND_NAMES.index("wheel")])
    with pytest.raises(ConfigError, match="force_caps"):
        MappingConfig(**{**CFG.__dict__, "force_caps": (1.0,) * 7})
    with pytest.raises(ConfigError, match="force_caps"):
        MappingConfig(**{**CFG.__dict__, "force_caps": (0.0,) * 8})


WHEEL = COMMAND_NAMES.index("wheel")
# The wheel's per-direction values that even the pull out with the push (docs/teleop.md):
# the pull's gain is the push's times about the ratio of their forces (~21 N / ~2.5 N,
# measured), its deadzone scaled with it.
CART_GAINS = tuple(8.0 if i == WHEEL else g for i, g in enumerate(CFG.gains))
CART_DEADZONES = tuple(2.4 if i == WHEEL else d for i, d in enumerate(CFG.deadzones))


def cart() -> MappingConfig:
    return MappingConfig(
        **{**CFG.__dict__, "gains_negative": CART_GAINS, "deadzones_negative": CART_DEADZONES}
    )


def test_a_gain_and_a_deadzone_per_direction():
    two = cart()
    # eq. 9 with k- where p(pull) > p(push), k+ where p(push) > p(pull); shift deadzone
    pull = 0.6 * onehot("pull") + 0.1 * onehot("push")
    push = 0.6 * onehot("push") + 0.1 * onehot("pull")
    assert map_command(pull, 0.8, "right", two)[WHEEL] == pytest.approx(-(8.0 * 0.8 * 0.5 - 2.4))
    assert map_command(push, 0.8, "right", two)[WHEEL] == pytest.approx(1.0 * 0.8 * 0.5 - 0.3)
    assert two.negative_gains[WHEEL] == 8.0 and two.negative_deadzones[WHEEL] == 2.4
    # every other command, and the packaged table: one gain (eq. 10), the mirror image
    others = [i for i in range(8) if i != WHEEL]
    assert np.all(two.negative_gains[others] == np.asarray(two.gains)[others])
    assert map_command(pull, 0.8, "right", CFG)[WHEEL] == pytest.approx(-(0.8 * 0.5 - 0.3))
    one = MappingConfig(**{**CFG.__dict__, "gains_negative": (), "deadzones_negative": ()})
    assert one.negative_gains.tolist() == list(CFG.gains)
    assert map_command(pull, 0.8, "right", one)[WHEEL] == pytest.approx(-(0.8 * 0.5 - 0.3))
    # without deadzones: a pull at 1/8 of a push's force commands what the push does
    dz0 = (0.0,) * 8
    flat = MappingConfig(**{**two.__dict__, "deadzones": dz0, "deadzones_negative": dz0})
    for f in (0.4, 2.0, 3.5):
        a_push = map_command(onehot("push"), f, "right", flat)[WHEEL]
        assert map_command(onehot("pull"), f / 8, "right", flat)[WHEEL] == pytest.approx(-a_push)
    # an untouched patch (F_t ~ 0.2 N, a residual 25 % pull) stays inside the deadzone
    idle = 0.25 * onehot("pull") + 0.75 * onehot("no-touch")
    assert map_command(idle, 0.2, "right", two)[WHEEL] == 0.0
    assert map_command(idle, 0.2, "right", flat)[WHEEL] < 0  # it would not without it
    # shape_commands picks the deadzone by the sign of the command
    raw = np.zeros(8)
    raw[WHEEL] = -3.0
    assert shape_commands(raw, two)[WHEEL] == pytest.approx(-0.6)
    assert shape_commands(-raw, two)[WHEEL] == pytest.approx(2.7)


def test_the_packaged_wheel_keeps_one_gain_and_its_deadzone_rule():
    assert CFG.negative_gains[WHEEL] == CFG.gains[WHEEL] == 1.0
    k = CFG.negative_gains / np.asarray(CFG.gains)
    np.testing.assert_allclose(CFG.negative_deadzones, np.asarray(CFG.deadzones) * k)


def test_per_direction_values_are_optional_in_the_file_and_checked(tmp_path):
    text = DEFAULT_MAPPING_PATH.read_text()
    assert "gain_negative = 1.0" in text and "deadzone_negative = 0.3" in text
    cart_file = tmp_path / "cart.toml"
    cart_file.write_text(
        text.replace("gain_negative = 1.0", "gain_negative = 8.0").replace(
            "deadzone_negative = 0.3", "deadzone_negative = 2.4"
        )
    )
    assert MappingConfig.load(cart_file) == cart()
    one = tmp_path / "one.toml"
    one.write_text(text.replace("gain_negative = 1.0", "").replace("deadzone_negative = 0.3", ""))
    cfg = MappingConfig.load(one)
    assert cfg.gains_negative == cfg.gains and cfg.deadzones_negative == cfg.deadzones
    vx = tmp_path / "vx.toml"
    vx.write_text(
        text.replace("gain = 0.012        # (m/s)/N", "gain = 0.012\ngain_negative = 0.02")
    )
    assert MappingConfig.load(vx).gains_negative[0] == 0.02
    for name in ("gains_negative", "deadzones_negative"):
        with pytest.raises(ConfigError, match=name):
            MappingConfig(**{**CFG.__dict__, name: (1.0,) * 7})
        with pytest.raises(ConfigError, match=name):
            MappingConfig(**{**CFG.__dict__, name: (-1.0,) * 8})


def test_probability_difference_is_what_moves():
    p = 0.6 * onehot("torque-right") + 0.4 * onehot("torque-left")
    a = map_command(p, 5.0, "right", CFG)[0]
    assert a == pytest.approx(CFG.gains[0] * 5.0 * 0.2 - CFG.deadzones[0])


def test_deadzone_modes_shift_and_cut():
    cfg_cut = MappingConfig(**{**CFG.__dict__, "deadzone_mode": "cut"})
    raw = np.array([0.003, 0.005, 0.2, -0.05, 0.01, 0.0, 0.0, 0.0])
    shift = shape_commands(raw, CFG)
    cut = shape_commands(raw, cfg_cut)
    assert shift[0] == 0 and cut[0] == 0  # inside the 0.004 deadzone
    assert shift[1] == pytest.approx(0.001) and cut[1] == pytest.approx(0.005)
    assert shift[2] == pytest.approx(0.10) and cut[2] == pytest.approx(0.10)  # saturated
    assert shift[3] == pytest.approx(-0.03)  # wx deadzone 0.02


def test_both_sides_use_the_same_table():
    for slug in ("torque-forward", "grab-right", "grab-anticlock", "push"):
        r = map_command(onehot(slug), 6.0, "right", CFG)
        left = map_command(onehot(slug), 6.0, "left", CFG)
        np.testing.assert_allclose(left, r)


def test_mapper_averages_the_last_five_steps_with_equal_weights():
    m = Mapper(CFG)
    nt = onehot("no-touch")
    tr = onehot("torque-right")
    for _ in range(10):
        m.push(np.stack([nt, nt]), np.array([5.0, 5.0]))
    for k in range(1, 6):
        m.push(np.stack([nt, tr]), np.array([5.0, 5.0]))
        probs, _ = m.averaged()
        assert probs[1, class_index("torque-right")] == pytest.approx(k / 5)
    cmd = m.command()
    assert cmd[1, 0] == pytest.approx(CFG.gains[0] * 5.0 - CFG.deadzones[0])
    assert np.all(cmd[0] == 0)


def test_mapper_without_data_commands_nothing():
    assert np.all(Mapper(CFG).command() == 0)


def test_bad_mapping_files_raise_errors_that_name_the_problem(tmp_path):
    unknown = tmp_path / "m.toml"
    unknown.write_text("[commands.vq]\npositive='push'\n")
    with pytest.raises(UnknownNameError, match="vx"):
        MappingConfig.load(unknown)
    bad = tmp_path / "b.toml"
    bad.write_text(DEFAULT_MAPPING_PATH.read_text().replace('"torque-right"', '"torque-up"'))
    with pytest.raises(UnknownNameError, match="torque-left"):
        MappingConfig.load(bad)
    with pytest.raises(ConfigError):
        MappingConfig.load(tmp_path / "missing.toml")


def test_force_magnitude_is_the_sum_of_pad_forces_times_k_f_over_three():
    frame = np.zeros(301, dtype=np.float32)
    frame[0:3] = 0.5  # cell 0, three pads
    frame[7 * 10 : 7 * 10 + 3] = 0.25  # cell 10
    f = force_magnitude(frame, "right")
    assert f == pytest.approx(K_F_USED / 3 * (1.5 + 0.75), rel=1e-5)
    assert force_magnitude(np.zeros(301), "left") == 0.0


def test_pseudo_force_equals_the_skin_packages_eq3():
    from smi_console.control.force import pseudo_force_vector
    from smi_console.skin.pseudo_force import pseudo_force

    rng = np.random.default_rng(0)
    for side in ("left", "right"):
        frame = rng.uniform(0, 1, 301).astype(np.float32)
        np.testing.assert_allclose(pseudo_force_vector(frame, side), pseudo_force(frame, side))
