"""The pure range-search core of the imitation controller (issue #8, must-show 1)."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.search import RangeSearchImitation
from drake_mmimit.settings import (
    VARIANT_NAMES,
    NeighbourSettings,
    PressSettings,
    SearchSettings,
    SolveSettings,
    Variant,
)


def _linear_dataset(n=300, seed=0):
    """S = M A for a known M: 3 joints, sensed as 2 vision rows and 1 proprioception row."""
    rng = np.random.default_rng(seed)
    M = np.array([[0.8, -0.3, 0.1], [0.2, 0.5, -0.4], [0.0, 0.0, 1.0]])
    A = rng.uniform(-0.1, 0.1, (3, n))
    S = M @ A
    dataset = SensorimotorDataset(
        blocks={"vision": S[:2], "proprioception": S[2:]},
        A=A,
        joint_names=["a", "b", "c"],
        joint_lower=[-1, -1, -1],
        joint_upper=[1, 1, 1],
        duration=2.0,
        return_blocks={"vision": -S[:2], "proprioception": -S[2:]},
        A_return=-A,
    )
    return M, dataset


@pytest.mark.parametrize(
    "settings",
    [
        SearchSettings(NeighbourSettings(radius=0.05)),
        SearchSettings(NeighbourSettings(radius=0.05, include_return=True)),
        SearchSettings(NeighbourSettings(k_nearest=20)),
        SearchSettings(NeighbourSettings(radius=0.05, row_weights={"proprioception": 2.0})),
    ],
    ids=["paper", "return", "knn", "weighted"],
)
def test_the_core_drives_a_linear_system_to_its_target_within_one_percent_in_a_few_steps(settings):
    M, dataset = _linear_dataset()
    dut = RangeSearchImitation(dataset, {"vision": None, "proprioception": None}, settings, scale=1.0)
    target = np.array([0.04, -0.03, 0.02])  # within what one primitive does
    s = np.zeros(3)
    for _ in range(6):
        result = dut.command(target - s)
        assert not result.void and result.neighbours > 0
        s = s + M @ result.command  # the system's response to one control period
    assert np.linalg.norm(s - target) <= 0.01 * np.linalg.norm(target)


def test_a_search_with_no_neighbour_commands_zero_and_is_void():
    _, dataset = _linear_dataset()
    dut = RangeSearchImitation(dataset, {"vision": None}, SearchSettings(NeighbourSettings(radius=0.01)))
    result = dut.command([5.0, 5.0])  # far beyond anything explored
    assert result.void and result.neighbours == 0
    np.testing.assert_array_equal(result.command, np.zeros(3))


def test_the_command_is_scaled_from_the_half_stroke_to_the_control_period():
    _, dataset = _linear_dataset()
    one = RangeSearchImitation(dataset, {"vision": None}, SearchSettings(NeighbourSettings(radius=0.05)), scale=1.0)
    five = RangeSearchImitation(dataset, {"vision": None}, SearchSettings(NeighbourSettings(radius=0.05)), scale=5.0)
    e = [0.02, -0.01]
    np.testing.assert_allclose(five.command(e).command, 5.0 * one.command(e).command)


def test_non_negative_weights_are_non_negative():
    _, dataset = _linear_dataset()
    dut = RangeSearchImitation(
        dataset, {"vision": None}, SearchSettings(NeighbourSettings(radius=0.08), SolveSettings(solver="nnls"))
    )
    result = dut.command([0.03, 0.02])
    assert result.neighbours > 0 and np.all(result.weights >= 0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"settings": SearchSettings(NeighbourSettings(radius=0.0))}, "radius: expected a number > 0"),
        ({"settings": SearchSettings(NeighbourSettings(radius=float("nan")))}, "radius: expected a number > 0"),
        ({"settings": SearchSettings(solve=SolveSettings(solver="lasso"))}, "solver: expected one of"),
        ({"rows": {"touch": None}}, "the dataset has no 'touch'"),
        ({"rows": {"vision": [5]}}, "rows['vision']: expected indices in [0, 2)"),
        ({"settings": SearchSettings(NeighbourSettings(row_weights={"touch": 1.0}))}, "row_weights"),
    ],
)
def test_bad_settings_are_refused_with_one_line_naming_the_field(kwargs, message):
    _, dataset = _linear_dataset()
    args = {"rows": {"vision": None}, "settings": SearchSettings(), **kwargs}
    with pytest.raises((ConfigError, DatasetError)) as info:
        RangeSearchImitation(dataset, args["rows"], args["settings"])
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_posture_pull_moves_only_what_the_sensed_rows_do_not_feel():
    M, dataset = _linear_dataset()
    rows = {"vision": None}  # 2 sensed rows of a 3-joint arm: one direction unfelt
    plain = RangeSearchImitation(
        dataset, rows, SearchSettings(NeighbourSettings(k_nearest=40), SolveSettings(solver="jacobian"))
    )
    pulled = RangeSearchImitation(
        dataset,
        rows,
        SearchSettings(NeighbourSettings(k_nearest=40), SolveSettings(solver="jacobian", posture_gain=1.0)),
    )
    e = np.array([0.02, -0.01])
    extra = pulled.command(e, posture_error=[0.1, -0.2, 0.3]).command - plain.command(e).command
    assert np.linalg.norm(extra) > 1e-3  # the pull does move the joints
    np.testing.assert_allclose(M[:2] @ extra, 0.0, atol=1e-3 * np.linalg.norm(extra))  # unseen by vision


def test_the_solve_s_pseudo_inverse_is_numpys_bit_for_bit():
    """search._pinv (LAPACK's dgesdd through scipy, then pinv's operations) is what
    np.linalg.pinv returns, so the faster update (#15) plays the same runs."""
    from drake_mmimit.imitation.search import _pinv

    rng = np.random.default_rng(5)
    for shape in [(4, 20), (4, 30), (7, 20), (3, 3), (4, 2)]:
        for _ in range(50):
            a = rng.normal(size=shape) * rng.uniform(1e-3, 1.0, size=(shape[0], 1))
            assert np.array_equal(_pinv(a, 1e-15), np.linalg.pinv(a, rcond=1e-15))
            a[0] = 0.0  # a rank-deficient one: the cut-off
            assert np.array_equal(_pinv(a, 1e-15), np.linalg.pinv(a, rcond=1e-15))


def test_the_local_map_s_inverse_is_numpys_bit_for_bit():
    """search._inv (LAPACK's dgesv with the identity, through scipy) is np.linalg.inv, so
    the faster fit plays the same runs; a singular matrix raises numpy's LinAlgError."""
    from drake_mmimit.imitation.search import _inv

    rng = np.random.default_rng(6)
    eye = np.eye(7)
    for _ in range(200):
        a = rng.normal(size=(7, 20)) * rng.uniform(1e-3, 1.0, size=(7, 1))
        g = a @ a.T + 1e-4 * eye
        assert np.array_equal(_inv(g, eye), np.linalg.inv(g))
    with pytest.raises(np.linalg.LinAlgError):
        _inv(np.zeros((7, 7)), eye)


def test_the_kept_neighbours_and_map_command_what_a_fresh_search_commands_along_a_reach():
    """The neighbour list and the local map kept between ticks (refitted only when the k
    nearest change) give, tick by tick, the bits of a search built afresh for each tick."""
    _, dataset = _linear_dataset(n=400, seed=3)
    starts = {"vision": np.random.default_rng(1).uniform(0, 1, (2, 400))}
    starts["proprioception"] = np.random.default_rng(2).uniform(0, 1, (1, 400))
    dataset = SensorimotorDataset(
        blocks=dataset.blocks, A=dataset.A, joint_names=dataset.joint_names, joint_lower=dataset.joint_lower,
        joint_upper=dataset.joint_upper, duration=2.0, return_blocks=dataset.return_blocks,
        A_return=dataset.A_return, start_blocks=starts,
        return_start_blocks={m: b + 0.01 for m, b in starts.items()},
    )  # fmt: skip
    settings = SearchSettings(
        NeighbourSettings(k_nearest=8, near="posture", include_return=True), SolveSettings(solver="jacobian")
    )
    rows = {"vision": None, "proprioception": None}
    dut = RangeSearchImitation(dataset, rows, settings, scale=3.0)
    rng = np.random.default_rng(4)
    posture = np.array([0.4])
    for _ in range(200):
        posture = posture + rng.normal(0, 0.004, 1)
        e = rng.normal(0, 0.02, dut.M)
        fresh = RangeSearchImitation(dataset, rows, settings, scale=3.0)
        assert np.array_equal(dut.command(e, posture=posture).command, fresh.command(e, posture=posture).command)
    assert dut.neighbour_list.queries < 100 and dut.neighbour_list.changes < 200  # it kept them on some ticks


@pytest.mark.parametrize(
    "settings",
    [SearchSettings(NeighbourSettings(k_nearest=5)), SearchSettings(NeighbourSettings(radius=0.05))],
    ids=["knn", "radius"],
)
def test_columns_learned_while_playing_are_searched_beside_the_datasets_as_one_set(settings):
    """The extra columns (#17) are found exactly as if they were the dataset's last ones."""
    M, dataset = _linear_dataset(n=40)
    rng = np.random.default_rng(3)
    A_new = rng.uniform(-0.1, 0.1, (3, 6))
    S_new = M @ A_new
    rows = {"vision": None, "proprioception": None}
    dut = RangeSearchImitation(dataset, rows, settings, scale=1.0)
    both = SensorimotorDataset(
        blocks={
            "vision": np.hstack([dataset.blocks["vision"], S_new[:2]]),
            "proprioception": np.hstack([dataset.blocks["proprioception"], S_new[2:]]),
        },
        A=np.hstack([dataset.A, A_new]),
        joint_names=dataset.joint_names,
        joint_lower=dataset.joint_lower,
        joint_upper=dataset.joint_upper,
        duration=2.0,
    )
    reference = RangeSearchImitation(both, rows, settings, scale=1.0)
    for e in rng.uniform(-0.05, 0.05, (20, 3)):
        got = dut.command(e, extra=(S_new, A_new))
        want = reference.command(e)
        assert got.neighbours == want.neighbours
        np.testing.assert_allclose(got.command, want.command, rtol=1e-9, atol=1e-12)
    # No learned columns: exactly the dataset's search.
    assert np.array_equal(dut.command(e, extra=(np.zeros((3, 0)), np.zeros((3, 0)))).command, dut.command(e).command)


def _every_sense_dataset(n=30, seed=0) -> SensorimotorDataset:
    """A babbling of two joints recording every sense a variant may imitate, with its returns
    and where each stroke started."""
    rng = np.random.default_rng(seed)
    rows = {"proprioception": 2, "vision": 2, "fingertip": 2, "fingertip_depth": 1, "touch": 1}

    def blocks(m):
        return {
            k: (rng.integers(-1, 2, (r, m)).astype(float) if k == "touch" else rng.normal(0, 0.05, (r, m)))
            for k, r in rows.items()
        }

    return SensorimotorDataset(
        blocks=blocks(n),
        A=rng.normal(0, 0.1, (2, n)),
        joint_names=["a", "b"],
        joint_lower=[-1, -1],
        joint_upper=[1, 1],
        duration=2.0,
        normalisation={
            "fingertip": {"width": 320, "height": 240},
            "vision": {"width": 320, "height": 240},
            "fingertip_depth": {"near": 0.2, "far": 0.6},
        },
        return_blocks=blocks(n),
        A_return=rng.normal(0, 0.1, (2, n)),
        start_blocks={k: rng.uniform(0, 1, v.shape) for k, v in blocks(n).items()},
        return_start_blocks={k: rng.uniform(0, 1, v.shape) for k, v in blocks(n).items()},
    )


@pytest.mark.parametrize("name", VARIANT_NAMES)
def test_every_named_variant_builds_its_search_and_answers_a_wanted_change(name):
    """Each variant's settings, on the rows its controller searches (a press phase takes touch
    out of the rows), make a search that answers; caught late once (press_by_change weighted
    a touch row it does not search)."""
    preset = Variant(name)
    preset.search.validate()
    phased = preset.search.press.mode == "phase"
    rows = {m: None for m in preset.modalities if not (phased and m == "touch")}
    dut = RangeSearchImitation(_every_sense_dataset(), rows, preset.search, scale=1.0)
    out = dut.command(np.full(dut.M, 0.01), posture=np.full(2, 0.5))
    assert out.command.shape == (2,) and np.all(np.isfinite(out.command))


def test_a_press_phase_with_a_weighted_touch_row_is_one_line_naming_the_field():
    settings = SearchSettings(
        NeighbourSettings(k_nearest=5, row_weights={"touch": 0.25}), press=PressSettings(mode="phase")
    )
    with pytest.raises(ConfigError, match=r"neighbours.row_weights\['touch'\]: expected none with press.mode 'phase'"):
        settings.validate()
