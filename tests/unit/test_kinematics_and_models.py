"""The numpy DH model reproduces iKin's numbers (icub-facts.md); models are generated."""

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.kinematics import arm_frames, eye_optical_frame, palm_pose, project
from drake_mmimit.model_writer import MODEL_DIR, generated_files


def test_arm_at_zero_hangs_straight_down_as_ikin_says():
    frames = arm_frames(np.zeros(7))
    np.testing.assert_allclose(frames[0][:3, 3], [-0.0108, -0.1101, 0.1753], atol=1e-4)  # shoulder centre
    np.testing.assert_allclose(frames[4][:3, 3], [-0.0108, -0.1101, -0.1183], atol=1e-4)  # wrist centre
    np.testing.assert_allclose(frames[6][:3, 3], [-0.0108, -0.0841, -0.1808], atol=1e-4)  # palm


def test_palm_at_reference_pose_matches_ikin():
    q = np.deg2rad([-30, 30, 0, 45, 0, 0, 0])
    np.testing.assert_allclose(palm_pose(q)[:3, 3], [-0.304, -0.202, 0.026], atol=1e-3)


def test_left_eye_at_zero_looks_forward_from_ikin_position():
    X = eye_optical_frame([0, 0, 0, 0, 0])
    np.testing.assert_allclose(X[:3, 3], [-0.0564, -0.034, 0.3468], atol=1e-4)
    np.testing.assert_allclose(X[:3, 2], [-1, 0, 0], atol=1e-9)  # optical axis forward (-x)
    np.testing.assert_allclose(X[:3, 0], [0, 1, 0], atol=1e-9)  # image right = robot's right


def test_default_head_angles_centre_the_keyboard():
    X = eye_optical_frame([-15.5, 0, 19.5, -35, 0])
    uv = project(X, np.array([-0.29, -0.19, -0.02]), K.EYE_FX, K.EYE_FY, K.EYE_CX, K.EYE_CY)
    assert np.linalg.norm(uv - [160, 120]) < 10


def test_committed_model_files_are_what_the_writer_writes():
    for name, text in generated_files().items():
        assert (MODEL_DIR / name).read_text() == text, (
            f"models/{name} is stale: run python -m drake_mmimit.model_writer"
        )


def test_taxel_table_has_60_fingertip_and_48_palm_taxels():
    lines = generated_files()["icub_left_hand_taxels.csv"].strip().splitlines()[1:]
    parts = [line.split(",")[1] for line in lines]
    for i, finger in enumerate(K.FINGER_NAMES):
        assert parts[12 * i : 12 * (i + 1)] == [finger] * 12
    assert parts[60:] == ["palm"] * 48
    assert sum(line.endswith("thermal") for line in lines) == 4


def test_at_home_only_the_middle_pad_is_low_enough_to_press():
    """One press sounds one key: at the home pose every other fingertip is at least 2 cm
    above the middle finger's pad, and that pad is about 3 cm above the key tops."""
    from drake_mmimit.layout import finger_segments
    from drake_mmimit.scenario import Scenario
    from drake_mmimit.scripted import pad_position

    scenario = Scenario()
    q = np.deg2rad(scenario.arm.home_deg)
    X = palm_pose(q)
    middle = pad_position(q)[2]
    assert 0.025 < middle - scenario.keyboard.z < 0.035
    for finger in K.FINGER_NAMES:
        if finger == "middle":
            continue
        for p0, p1 in finger_segments(finger):
            lowest = min((X @ np.r_[p, 1.0])[2] for p in (p0, p1)) - K.FINGER_RADIUS
            assert lowest - middle >= 0.02, finger
