"""The press as a phase of its own (issue "The learned press", item 3), on synthetic data:
the press direction learned from babbled strokes, the phases, and what each phase asks of
the solve."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.press import (
    DESCEND,
    FOLLOW,
    HOLD,
    LIFT,
    learn_press_direction,
    next_phase,
    press_geometry,
    wanted_displacement,
)
from drake_mmimit.settings import PressSettings

ROWS = {"proprioception": [0], "fingertip": [0, 1], "fingertip_depth": [0]}
NORMALISATION = {"fingertip": {"width": 320, "height": 240}, "fingertip_depth": {"near": 0.2, "far": 0.6}}
GEOMETRY = press_geometry(ROWS, NORMALISATION)
#: the way a press moves the fingertip here: 16 px down the image, 12 mm further from the eye
DOWN = np.array([0.0, 0.0, 16 / 240, 12 / 400])


def _dataset(n=40, seed=0, touching=True) -> SensorimotorDataset:
    rng = np.random.default_rng(seed)
    touch = np.zeros((1, n))
    if touching:
        touch[0, :6], touch[0, 6:10] = 1.0, -1.0
    S = rng.normal(0, 0.02, (4, n))  # the other strokes move anywhere
    S[:, :6] = DOWN[:, None] + rng.normal(0, 0.01, (4, 6))  # those that made touch went down
    S[:, 6:10] = -DOWN[:, None] + rng.normal(0, 0.01, (4, 4))  # those that lost it came up
    return SensorimotorDataset(
        blocks={"proprioception": S[:1], "fingertip": S[1:3], "fingertip_depth": S[3:], "touch": touch},
        A=rng.normal(0, 0.1, (1, n)),
        joint_names=["a"],
        joint_lower=[-1],
        joint_upper=[1],
        duration=2.0,
        normalisation=NORMALISATION,
    )


def test_the_press_direction_is_where_the_strokes_that_made_touch_went_and_those_that_lost_it_came_from():
    dut = learn_press_direction(_dataset(), ROWS, GEOMETRY, include_return=False)
    assert (dut.onsets, dut.releases) == (6, 4)
    expected = DOWN / np.linalg.norm(DOWN)
    assert dut.vector[0] == 0.0  # nothing on the held joint's row
    assert np.degrees(np.arccos(dut.vector @ expected)) < 10.0
    # one millimetre of depth along it: per_mm of the vector moves the depth row by 1/400
    assert dut.vector[3] * dut.per_mm == pytest.approx(1 / 400)
    fallback = learn_press_direction(_dataset(touching=False), ROWS, GEOMETRY, include_return=False)
    assert (fallback.onsets, fallback.releases) == (0, 0) and np.array_equal(fallback.vector, [0, 0, 0, 1.0])


def test_the_press_needs_the_fingertips_image_point_and_depth():
    with pytest.raises(ConfigError, match="fingertip's image point and depth"):
        press_geometry({"proprioception": [0], "vision": [0, 1]}, NORMALISATION)


SETTINGS = PressSettings(mode="phase")


def _next(phase, **senses):
    given = {"touch_reference": False, "touching": False, "heard": False, "lateral_px": 0.0, "overshoot_mm": -10.0}
    return next_phase(phase, **{**given, **senses}, settings=SETTINGS)


@pytest.mark.parametrize(
    "phase, senses, expected",
    [
        (FOLLOW, {}, FOLLOW),
        (FOLLOW, {"touch_reference": True}, DESCEND),
        (FOLLOW, {"touching": True, "lateral_px": 1.0}, FOLLOW),  # waiting on the key's top
        (FOLLOW, {"touching": True, "lateral_px": 9.0}, LIFT),  # a neighbour brushed near the keys
        (FOLLOW, {"heard": True}, FOLLOW),  # its key, before the teacher's sounded: wait on it
        (FOLLOW, {"heard": True, "lateral_px": 9.0}, LIFT),  # a neighbour's note
        (DESCEND, {"touch_reference": True}, DESCEND),
        (DESCEND, {"touch_reference": True, "touching": True}, DESCEND),  # touched, not yet sounding
        (DESCEND, {"touch_reference": True, "touching": True, "heard": True}, HOLD),
        (DESCEND, {"touch_reference": True, "touching": True, "lateral_px": 9.0}, LIFT),  # off the key: again
        (DESCEND, {"touch_reference": True, "overshoot_mm": 8.0}, LIFT),  # pressed on what does not sound
        (DESCEND, {"touching": True}, LIFT),  # the reference let go before it sounded
        (DESCEND, {}, FOLLOW),
        (HOLD, {"touch_reference": True, "touching": True, "heard": True}, HOLD),
        (HOLD, {"touch_reference": True, "touching": True}, HOLD),  # a key slipping is not pressed again
        (HOLD, {"touching": True, "heard": True}, LIFT),
        (LIFT, {"touching": True, "overshoot_mm": 1.0}, LIFT),
        (LIFT, {"heard": True}, LIFT),
        (LIFT, {"heard": True, "overshoot_mm": -30.0}, FOLLOW),  # far above: not this press's key
        (LIFT, {"touching": True, "overshoot_mm": -3.0}, FOLLOW),  # back above the reference's depth
        (LIFT, {}, FOLLOW),
        (FOLLOW, {"touching": True, "lateral_px": 9.0, "overshoot_mm": -20.0}, FOLLOW),  # a wrong reading
        (LIFT, {"touch_reference": True}, DESCEND),  # a repeated note: released, then pressed again
    ],
)
def test_the_phases_follow_the_touch_reference_the_sensed_touch_and_the_key_heard(phase, senses, expected):
    assert _next(phase, **senses) == expected


def _wanted(phase, e, touching=False):
    direction = learn_press_direction(_dataset(), ROWS, GEOMETRY, include_return=False)
    out = np.zeros(4)
    moves = wanted_displacement(
        phase,
        np.asarray(e, float),
        touching=touching,
        direction=direction,
        geometry=GEOMETRY,
        settings=SETTINGS,
        period=0.2,
        out=out,
    )
    return moves, out, direction


def test_each_phase_asks_the_solve_for_its_own_displacement():
    p = learn_press_direction(_dataset(), ROWS, GEOMETRY, include_return=False)
    across = np.array([0.0, 10 / 320, 0.0, 0.0])  # 10 px along the image's x, across the press
    held = np.array([0.01, 0.0, 0.0, 0.0])
    # Hold: nothing to solve.
    assert not _wanted(HOLD, held + across)[0]
    # Follow, off to the side, the reference deeper: go across, no deeper.
    _, out, _ = _wanted(FOLLOW, held + across + 0.5 * p.vector)
    assert out @ p.vector <= 1e-12 and out[1] > 0 and out[0] == pytest.approx(0.01)
    # Descend, on the reference: at least the descent a tick along the press direction.
    _, out, _ = _wanted(DESCEND, held)
    assert out @ p.vector / p.per_mm == pytest.approx(SETTINGS.descent_mm_s * 0.2)
    # Descend, the reference far deeper: at most the approach a tick.
    _, out, _ = _wanted(DESCEND, held + 100 * p.per_mm * p.vector)
    assert out @ p.vector / p.per_mm == pytest.approx(SETTINGS.approach_mm_s * 0.2)
    # Touching: no sliding across the key, only the press (and the held joint).
    _, out, _ = _wanted(DESCEND, held + across, touching=True)
    assert out[1] == pytest.approx(p.vector[1] * out @ p.vector) and out[0] == pytest.approx(0.01)
    assert out @ p.vector / p.per_mm == pytest.approx(SETTINGS.descent_mm_s * 0.2)
    # Lift: straight back up along the press direction.
    _, out, _ = _wanted(LIFT, held + across, touching=True)
    assert -(out @ p.vector) / p.per_mm == pytest.approx(SETTINGS.lift_mm_s * 0.2)


@pytest.mark.parametrize(
    "senses, expected",
    [
        ({"touching": True, "overshoot_mm": 1.0}, DESCEND),  # on the key, not yet deep enough
        ({"touching": True, "overshoot_mm": SETTINGS.deaf_hold_mm}, HOLD),  # deep enough: it sounds
        ({"touching": True, "overshoot_mm": 4.0, "lateral_px": 9.0}, LIFT),  # deep, off the key
        ({"overshoot_mm": 4.0}, DESCEND),  # deep but touching nothing: no press held
    ],
)
def test_deaf_a_descent_holds_on_touch_alone_once_deep_enough(senses, expected):
    """Issue #31: nothing heard, the press is made on touch alone."""
    given = {"touch_reference": True, "touching": False, "heard": False, "lateral_px": 0.0, **senses}
    assert next_phase(DESCEND, **given, settings=SETTINGS, deaf=True) == expected
    assert next_phase(DESCEND, **{**given, "heard": False}, settings=SETTINGS) != HOLD  # hearing, it waits
