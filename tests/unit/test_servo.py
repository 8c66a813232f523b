"""The baseline's law on learned models (imitation/servo.py), on synthetic babbling: a linear
"arm" whose fingertip moves by a known matrix, so the learned map and the command can be checked."""

import ast
from pathlib import Path

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.imitation.servo import (
    FOLLOW,
    HOLD,
    LIFT,
    PRESS,
    LearnedServo,
    ServoState,
    TeacherPace,
    next_phase,
    teacher_pace,
)
from drake_mmimit.settings import ServoSettings

ROOT = Path(__file__).resolve().parents[2]
J = 7
HELD = [2]
#: The synthetic arm: the fingertip's (x, y, depth) change per rad/s over a half-stroke.
TRUE_MAP = np.array(
    [
        [0.02, -0.01, 0.03, 0.00, 0.01, 0.00, 0.005],
        [0.00, 0.02, -0.01, 0.01, 0.00, 0.01, 0.000],
        [0.01, 0.00, 0.00, 0.02, 0.00, -0.01, 0.010],
    ]
)
HALF_STROKE_S = 0.5
PACE = TeacherPace(lateral_px_s=60.0, depth_mm_s=100.0, descent_mm=15.0)


def _babbling(n=60, seed=0):
    rng = np.random.default_rng(seed)
    starts = rng.uniform(0.3, 0.7, (J, n))
    A = rng.uniform(-0.3, 0.3, (J, n))
    return starts, TRUE_MAP @ A, A


def _dut(settings=None, period=0.05, **kw):
    starts, S, A = _babbling()
    return LearnedServo(
        starts,
        S,
        A,
        half_stroke_s=HALF_STROKE_S,
        period=period,
        held=HELD,
        span=np.full(J, 2.0),
        image_size=(320.0, 240.0),
        depth_mm_per_unit=400.0,
        pace=PACE,
        settings=settings or ServoSettings(),
        max_joint_speed=np.deg2rad(100.0),
        **kw,
    )


def _state():
    sizes = ServoState.sizes(J)
    return ServoState(**{name: np.zeros(n) for name, n in sizes.items()})


def _step(dut, state, s, r, **senses):
    out = np.zeros(J)
    flags = {"touch_reference": False, "touching": False, "heard": False} | senses
    phase = dut.step(state, np.full(J, 0.5), np.asarray(s, float), np.asarray(r, float), out=out, **flags)
    return phase, out


def test_the_learned_map_moves_the_fingertip_towards_its_reference_with_the_held_joint_still():
    dut, state = _dut(ServoSettings(posture_gain=0.0, feedforward=False)), _state()
    s, r = np.array([0.5, 0.5, 0.5]), np.array([0.504, 0.498, 0.5])
    phase, v = _step(dut, state, s, r)
    assert phase == FOLLOW
    assert v[HELD[0]] == 0.0
    moved = TRUE_MAP @ v / HALF_STROKE_S  # the fingertip's velocity (normalised / s) this command makes
    px_s = moved[:2] * [320, 240]
    wanted_px_s = 10.0 * (r - s)[:2] * [320, 240]  # the default gain, 10/s
    assert np.allclose(px_s, wanted_px_s, rtol=0.05, atol=0.5)
    assert abs(moved[2] * 400.0) < 0.5  # no depth wanted: (almost) none made


def test_the_speeds_are_bounded_per_second_by_the_teachers_pace():
    dut, state = _dut(ServoSettings(posture_gain=0.0, feedforward=False)), _state()
    _, v = _step(dut, state, [0.2, 0.2, 0.5], [0.8, 0.8, 0.5])  # far away: a large error
    moved = TRUE_MAP @ v / HALF_STROKE_S
    assert np.hypot(*(moved[:2] * [320, 240])) <= 1.5 * PACE.lateral_px_s * 1.05


def test_a_press_aims_deeper_than_the_teacher_and_holds_once_heard_then_lifts_when_the_reference_lets_go():
    dut, state = _dut(ServoSettings(posture_gain=0.0, feedforward=False)), _state()
    s = np.array([0.5, 0.5, 0.5])
    phase, v = _step(dut, state, s, s, touch_reference=True)
    assert phase == PRESS
    down = (TRUE_MAP @ v)[2]
    assert down > 0  # deeper: the teacher's depth plus press_mm
    phase, v = _step(dut, state, s, s, touch_reference=True, touching=True, heard=True)
    assert phase == HOLD and not v.any()
    phase, v = _step(dut, state, s, s, touch_reference=False, touching=True, heard=True)
    assert phase == LIFT and (TRUE_MAP @ v)[2] < 0  # up
    phase, _ = _step(dut, state, s, s)
    assert phase == FOLLOW


def test_a_press_that_does_not_sound_goes_on_towards_the_stop_but_no_further_than_its_overshoot():
    cfg = ServoSettings(posture_gain=0.0, feedforward=False)
    dut, state = _dut(cfg), _state()
    r = np.array([0.5, 0.5, 0.5])
    aims = []
    for _ in range(200):  # the fingertip already at its aim each tick, nothing heard
        s = r.copy()
        s[2] = state.aim[0] if state.started[0] else r[2]
        _step(dut, state, s, r, touch_reference=True, touching=True)
        aims.append(state.aim[0])
    assert aims[-1] > aims[1]
    assert aims[-1] == pytest.approx(r[2] + (cfg.press_mm + cfg.overshoot_mm) / 400.0)


def test_phases_are_decided_only_where_a_sense_must():
    kw = {"touching": False, "heard": False, "far_off": False}
    assert next_phase(FOLLOW, touch_reference=True, **kw) == PRESS
    assert next_phase(FOLLOW, touch_reference=False, **(kw | {"touching": True})) == FOLLOW  # on its own key
    assert next_phase(FOLLOW, touch_reference=False, **(kw | {"touching": True, "far_off": True})) == LIFT
    assert next_phase(PRESS, touch_reference=True, **(kw | {"heard": True})) == HOLD
    assert next_phase(PRESS, touch_reference=False, **kw) == FOLLOW
    assert next_phase(HOLD, touch_reference=False, **(kw | {"touching": True})) == LIFT
    assert next_phase(LIFT, touch_reference=False, **(kw | {"heard": True})) == LIFT
    assert next_phase(LIFT, touch_reference=True, **kw) == PRESS


def test_the_joint_limits_are_kept():
    dut, state = _dut(ServoSettings(posture_gain=0.0, feedforward=False)), _state()
    out = np.zeros(J)
    q = np.full(J, 0.5)
    q[0] = 1.0 - 0.02  # at its margin
    dut.step(state, q, np.array([0.2, 0.2, 0.5]), np.array([0.8, 0.8, 0.5]), touch_reference=False,
             touching=False, heard=False, out=out)  # fmt: skip
    assert out[0] <= 0.0


def test_the_null_space_pull_does_not_move_the_fingertip():
    pulled = _dut(ServoSettings(posture_gain=3.0, feedforward=False))
    state = _state()
    s = np.array([0.5, 0.5, 0.5])
    out = np.zeros(J)
    q0 = np.full(J, 0.5)
    pulled.step(state, q0, s, s, touch_reference=False, touching=False, heard=False, out=out)  # the start posture kept
    q = q0 + 0.05
    pulled.step(state, q, s, s, touch_reference=False, touching=False, heard=False, out=out)
    assert np.abs(out).max() > 0.01  # it pulls
    assert np.abs(TRUE_MAP @ out / HALF_STROKE_S * [320, 240, 400]).max() < 1.0  # < 1 px (mm) a second


def test_the_local_map_is_refitted_only_when_the_neighbours_change():
    dut, state = _dut(), _state()
    _step(dut, state, [0.5, 0.5, 0.5], [0.5, 0.5, 0.5])
    _step(dut, state, [0.5, 0.5, 0.5], [0.5, 0.5, 0.5])  # the same posture: the same neighbours
    assert dut.fits == 1
    out = np.zeros(J)
    far = np.full(J, 0.5)
    far[0] = 0.35
    dut.step(state, far, np.full(3, 0.5), np.full(3, 0.5), touch_reference=False, touching=False, heard=False, out=out)
    assert dut.fits == 2


def test_the_lead_of_its_touch_reference_is_its_own_loops_descent_and_slower_at_a_lower_gain():
    fast = _dut(ServoSettings(gain_per_s=10.0, touch_lead="descent"))
    slow = _dut(ServoSettings(gain_per_s=5.0, touch_lead="descent"))
    assert 0.1 < fast.press_lead_s() < slow.press_lead_s() < 2.0
    assert _dut(ServoSettings(touch_lead="none")).press_lead_s() == 0.0  # it follows the teacher's descent
    assert _dut(ServoSettings(gain_per_s=10.0, touch_lead="lag")).press_lead_s() == pytest.approx(0.1)
    with pytest.raises(ConfigError, match="servo.touch_lead: expected one of"):
        _dut(ServoSettings(touch_lead="early"))


def test_the_teachers_pace_is_read_from_its_fingertip():
    t = np.arange(0, 2, 0.05)
    depth = np.where(t < 1.0, 0.5, 0.5 + 0.02 * np.clip((t - 1.0) / 0.2, 0, 1))  # 8 mm down in 0.2 s
    x = 0.5 + 0.1 * np.clip(t / 0.5, 0, 1)  # 32 px in 0.5 s
    fingertip = np.c_[x, np.full_like(t, 0.5)]
    touch = (t >= 1.15).astype(float)
    pace = teacher_pace(t, fingertip, depth, touch, (320.0, 240.0), 400.0)
    assert pace.lateral_px_s == pytest.approx(64.0, rel=0.01)
    assert pace.depth_mm_s == pytest.approx(40.0, rel=0.01)
    assert pace.descent_mm == pytest.approx(6.0, rel=0.01)


def test_bad_settings_and_columns_are_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"servo.gain_per_s: expected a number in \(0, 100\]"):
        _dut(ServoSettings(gain_per_s=0.0))
    starts, S, A = _babbling()
    with pytest.raises(DatasetError, match="columns"):
        LearnedServo(starts, S[:2], A, half_stroke_s=0.5, period=0.05, held=[], span=np.ones(J),
                     image_size=(320, 240), depth_mm_per_unit=400.0, pace=PACE, settings=ServoSettings(),
                     max_joint_speed=1.0)  # fmt: skip


def _package_imports(module_path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(module_path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return found


def test_the_learned_controllers_use_no_model_of_the_robot_the_camera_or_the_keyboard():
    """Everything the learned controllers import, within the package and transitively: no
    plant, scene geometry, kinematics, camera or keyboard model of ours, no Drake multibody or
    geometry."""
    models = {"kinematics", "geometry", "layout", "icub_constants", "keyboard", "station", "model_writer", "scripted"}
    models = {f"drake_mmimit.{m}" for m in models}
    seen, todo = set(), ["drake_mmimit.imitation.servo_controller", "drake_mmimit.imitation.controller"]
    bad = []
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        path = ROOT / (module.replace(".", "/") + ".py")
        for imported in _package_imports(path):
            if imported in models or imported.startswith(("pydrake.multibody", "pydrake.geometry")):
                bad.append(f"{module} imports {imported}")
            if imported.startswith("drake_mmimit.") and (ROOT / (imported.replace(".", "/") + ".py")).is_file():
                todo.append(imported)
    assert "drake_mmimit.imitation.servo" in seen
    assert not bad
