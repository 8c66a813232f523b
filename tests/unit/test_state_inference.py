"""The state of a missing sense inferred from the senses left (paper II-C; issue #31), on
synthetic babbling where the missing sense is a known function of the others."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.state_inference import StateInferenceCore

WIDTH, HEIGHT = 320, 240
KEY_TOP = 0.45  # the depth (normalised) past which the synthetic fingertip is on a key


def _senses(q: np.ndarray) -> dict[str, np.ndarray]:
    """A three-joint arm seen by an eye (q: 3 x n, normalised): the fingertip's image point,
    its depth and touch (depth past the key's top), smooth functions of the posture."""
    a, b, c = q
    x = 0.5 + 0.25 * np.sin(1.2 * a - 0.4) + 0.1 * np.cos(1.5 * b)
    y = 0.4 + 0.2 * np.cos(a + 0.3 * b) + 0.15 * c
    depth = 0.3 + 0.2 * b + 0.1 * np.sin(2.0 * c)
    return {
        "proprioception": q,
        "fingertip": np.vstack([x, y]),
        "fingertip_depth": depth[None],
        "touch": (depth > KEY_TOP).astype(float)[None],
    }


def _babbling(n: int, seed: int = 0) -> SensorimotorDataset:
    """n strokes from random postures: each stroke's start, middle and end are sensed."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(0, 1, (3, n))
    q1 = np.clip(q0 + rng.uniform(-0.1, 0.1, (3, n)), 0, 1)
    q2 = np.clip(q1 + rng.uniform(-0.1, 0.1, (3, n)), 0, 1)
    s0, s1, s2 = _senses(q0), _senses(q1), _senses(q2)
    return SensorimotorDataset(
        blocks={m: s1[m] - s0[m] for m in s0},
        A=rng.uniform(-1, 1, (3, n)),
        joint_names=["a", "b", "c"],
        joint_lower=np.zeros(3),
        joint_upper=np.ones(3),
        duration=2.0,
        return_blocks={m: s2[m] - s1[m] for m in s0},
        A_return=rng.uniform(-1, 1, (3, n)),
        start_blocks=s0,
        return_start_blocks=s1,
    )


def test_touch_is_recovered_from_the_image_point_depth_and_posture_on_all_but_1_percent_of_ticks():
    # (measured: 0.75% wrong; the 3 nearest states' vote, 1.65%: its boundary is coarser)
    dut = StateInferenceCore.from_dataset(
        _babbling(3000),
        {"fingertip": 1.0, "fingertip_depth": 1.0, "proprioception": 0.3},
        "touch",
        method="local_linear",  # a local linear classifier: the fit thresholded at 0.5
        k=20,
    )
    # A run of ticks: postures the babbling never visited exactly.
    q = np.random.default_rng(7).uniform(0.05, 0.95, (3, 2000))
    s = _senses(q)
    source = np.vstack([s["fingertip"], s["fingertip_depth"], s["proprioception"]])
    inferred = np.array([dut.infer(source[:, i])[0] > 0.5 for i in range(q.shape[1])])
    wrong = np.mean(inferred != (s["touch"][0] > 0.5))
    assert 0.2 < s["touch"].mean() < 0.8  # both touch and no touch are on the test's ticks
    assert wrong <= 0.01, wrong


def test_a_held_touch_stays_inferred_where_a_change_of_zero_would_lose_it():
    dut = StateInferenceCore.from_dataset(
        _babbling(3000), {"fingertip": 1.0, "fingertip_depth": 1.0, "proprioception": 0.3}, "touch"
    )
    q = np.array([[0.5], [0.9], [0.3]])  # deep on the key
    s = _senses(q)
    source = np.r_[s["fingertip"][:, 0], s["fingertip_depth"][:, 0], s["proprioception"][:, 0]]
    assert s["touch"][0, 0] == 1.0
    assert all(dut.infer(source)[0] > 0.5 for _ in range(5))  # the same state, tick after tick


def test_the_image_point_is_recovered_from_proprioception_within_a_pixel():
    dut = StateInferenceCore.from_dataset(
        _babbling(2000), {"proprioception": 1.0}, "fingertip", method="local_linear", k=30
    )
    q = np.random.default_rng(8).uniform(0.05, 0.95, (3, 500))
    truth = _senses(q)["fingertip"]
    got = np.array([dut.infer(q[:, i]) for i in range(q.shape[1])]).T
    px = np.hypot((got[0] - truth[0]) * WIDTH, (got[1] - truth[1]) * HEIGHT)
    assert px.max() <= 1.0, px.max()
    # A nearest state alone (the same states, no local map) is several pixels off.
    nearest = StateInferenceCore.from_dataset(_babbling(2000), {"proprioception": 1.0}, "fingertip", k=1)
    got1 = np.array([nearest.infer(q[:, i]) for i in range(q.shape[1])]).T
    assert np.median(np.hypot((got1[0] - truth[0]) * WIDTH, (got1[1] - truth[1]) * HEIGHT)) > 1.0


def test_the_babbled_states_are_each_strokes_start_middle_and_end_once_each():
    d = _babbling(5)
    states = d.states(["proprioception"])
    expected = np.hstack([d.start_blocks["proprioception"], d.return_start_blocks["proprioception"]])
    expected = np.hstack([expected, expected[:, 5:] + d.return_blocks["proprioception"]])
    assert states.shape == (3, 15)
    assert {tuple(c) for c in states.T} == {tuple(c) for c in expected.T}


def test_a_dataset_without_the_babbled_states_says_to_babble_again():
    d = _babbling(5)
    d.start_blocks, d.return_start_blocks = {}, {}
    with pytest.raises(DatasetError, match="start_blocks: .*babble again"):
        StateInferenceCore.from_dataset(d, {"proprioception": 1.0}, "touch")


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"method": "mean"}, "method"),
        ({"k": 0}, "k"),
        ({"method": "local_linear", "k": 3}, "k"),
        ({"weights": [1.0, -1.0, 1.0]}, "weights"),
    ],
)
def test_bad_settings_name_the_field(kwargs, field):
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match=f"^{field}: expected"):
        StateInferenceCore(rng.random((3, 20)), rng.random((1, 20)), **kwargs)


def test_a_source_of_the_wrong_size_names_it():
    dut = StateInferenceCore(np.random.default_rng(0).random((3, 20)), np.zeros((1, 20)))
    with pytest.raises(ConfigError, match="^s_source: expected 3 values"):
        dut.infer([0.1, 0.2])


def test_a_sense_missing_this_tick_is_left_out_of_the_distance():
    d = _babbling(3000)
    dut = StateInferenceCore.from_dataset(d, {"fingertip": 1.0, "fingertip_depth": 1.0, "proprioception": 0.3}, "touch")
    s = _senses(np.array([[0.5], [0.9], [0.3]]))
    hidden = np.r_[np.nan, np.nan, s["fingertip_depth"][:, 0], s["proprioception"][:, 0]]  # the marker hidden
    assert dut.infer(hidden)[0] > 0.5
    with pytest.raises(ConfigError, match="^s_source: expected at least one finite"):
        dut.infer(np.full(6, np.nan))


def test_the_keys_plane_by_logistic_regression_reaches_states_babbling_never_visited():
    """Touch is a plane in the eye's image and depth here (the keys' tops seen from above): the
    logistic fit over the babbled states of one half of the image infers it in the other half,
    where the nearest babbled states (another part of the keys, at another depth) do not."""
    rng = np.random.default_rng(3)

    def senses(n, x_range):
        x = rng.uniform(*x_range, n)
        y = rng.uniform(0.3, 0.7, n)
        depth = rng.uniform(0.3, 0.7, n)
        top = 0.45 + 0.2 * (x - 0.5) - 0.1 * (y - 0.5)  # the keys' tops: deeper to the right
        return np.vstack([x, y, depth]), (depth > top).astype(float)[None]

    babbled, touched = senses(400, (0.1, 0.5))
    ticks, truth = senses(1000, (0.5, 0.9))
    dut = StateInferenceCore(babbled, touched, method="logistic")
    wrong = np.mean([(dut.infer(ticks[:, i])[0] > 0.5) != truth[0, i] for i in range(1000)])
    assert wrong <= 0.01, wrong
    vote = StateInferenceCore(babbled, touched, method="vote", k=3)
    assert np.mean([(vote.infer(ticks[:, i])[0] > 0.5) != truth[0, i] for i in range(1000)]) > 0.05
    with pytest.raises(DatasetError, match="^states: expected one binary target row"):
        StateInferenceCore(babbled, babbled[:1], method="logistic")
