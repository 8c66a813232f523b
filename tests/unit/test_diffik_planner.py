"""The model-based baseline's one step (issue #9): the reference back-projected through the
camera model, and Drake's DifferentialInverseKinematics moving the pad towards it with the
held joint still."""

import numpy as np

from drake_mmimit.imitation.diffik import MAX_PAD_SPEED_M_S, DiffIKPlanner
from drake_mmimit.layout import hand_centre
from drake_mmimit.scenario import Scenario


def test_one_diffik_step_moves_the_pad_towards_its_target_and_holds_the_broken_joint():
    scenario = Scenario()
    dut = DiffIKPlanner(scenario, period=0.2, constrained=[2])
    q = dut.home
    tracked, reference = np.array([0.50, 0.60]), np.array([0.46, 0.63])
    v = dut.step(q, tracked, reference, 0.0)
    assert abs(v[2]) < 1e-12 and np.abs(v).max() <= np.deg2rad(scenario.arm.velocity_limit_deg_s) + 1e-9
    V, J, target = dut.task(q, tracked, reference, 0.0)
    moved = J @ v
    assert np.dot(moved, V) / (np.linalg.norm(moved) * np.linalg.norm(V)) > 0.95
    assert np.linalg.norm(moved) <= MAX_PAD_SPEED_M_S + 1e-9


def test_the_target_is_on_the_ray_of_the_reference_moved_by_the_trackers_offset():
    dut = DiffIKPlanner(Scenario(), period=0.2, constrained=[2])
    dut.plant.SetPositions(dut.context, dut.home)
    centre = dut.hand.CalcPoseInWorld(dut.context).multiply(hand_centre())
    tracked = dut.pixel(centre) / dut.size  # a tracker with no bias
    reference = tracked + np.array([0.02, -0.01])
    _, _, target = dut.task(dut.home, tracked, reference, 0.0)
    assert np.allclose(dut.pixel(target + dut.home_centre_minus_pad), reference * dut.size, atol=1e-6)
    assert abs(target[2] - dut.pad_height[0]) < 1e-9


def test_pressing_asks_for_a_lower_pad_than_hovering():
    dut = DiffIKPlanner(Scenario(), period=0.2, constrained=[2])
    point = np.array([0.5, 0.6])
    hover, press = (dut.task(dut.home, point, point, t)[2] for t in (0.0, 1.0))
    assert hover[2] - press[2] > 0.03


def test_over_a_black_key_the_pad_hovers_and_presses_its_rise_higher_and_over_a_white_key_as_before():
    # The key under the target sets the keys' height: a black key's top stands its rise above the
    # white keys' (aimed at the white keys' height, a black key was pressed into its stop).
    from drake_mmimit import icub_constants as K
    from drake_mmimit.geometry import X_WKeyboard
    from drake_mmimit.layout import key_layout

    scenario = Scenario()
    clearance, depth = 0.01, 0.0095  # the baseline's at a tempo
    dut = DiffIKPlanner(
        scenario,
        period=0.05,
        constrained=[2],
        aim="fingertip",
        clearance_m=clearance,
        gain_per_s=10.0,
        press_depth_m=depth,
    )
    X_WK, keys = X_WKeyboard(scenario), {k["name"]: k for k in key_layout()}
    white_top = X_WK.translation()[2]
    assert dut.pad_height == {0: white_top + clearance, 1: white_top - depth}  # the white keys' own
    dut.plant.SetPositions(dut.context, dut.home)
    tracked = dut.pixel(dut.hand.CalcPoseInWorld(dut.context).multiply(dut.centre_in_hand)) / dut.size  # no bias
    for name, x, rise in (("A#4", keys["A#4"]["x"], K.BLACK_KEY_RISE), ("F4", -0.03, 0.0), ("E4", -0.13, 0.0)):
        for touch, height in ((0.0, rise + clearance), (1.0, rise - depth)):
            aimed = X_WK.multiply(np.array([x, keys[name]["y"], height]))  # the pad's target on that key
            reference = dut.pixel(aimed + dut.home_centre_minus_pad) / dut.size
            _, _, target = dut.task(dut.home, tracked, reference, touch)
            assert np.allclose(target, aimed, atol=1e-9), (name, touch)
            assert dut.key_rise(target) == rise


def test_the_slow_tasks_pad_keeps_the_white_keys_heights_over_a_black_key():
    # Its pad starts over F#4, 25 mm above the keys: raised there it played F4 G4 differently.
    dut = DiffIKPlanner(Scenario(), period=0.2, constrained=[2], aim="fingertip")
    dut.plant.SetPositions(dut.context, dut.home)
    X_WH = dut.hand.CalcPoseInWorld(dut.context)
    tracked = dut.pixel(X_WH.multiply(dut.centre_in_hand)) / dut.size
    _, _, target = dut.task(dut.home, tracked, tracked, 0.0)  # over the black key at the home pose
    assert dut.key_rise(target) > 0 and abs(target[2] - dut.pad_height[0]) < 1e-12
