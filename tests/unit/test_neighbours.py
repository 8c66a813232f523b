"""The neighbour list (imitation/neighbours.py): the kd-tree's answer, asked again only when
it can have changed."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.imitation.neighbours import NearestColumns


def _brute(points, q, k):
    d = np.linalg.norm(points - q[None, :], axis=1)
    return np.sort(np.argsort(d, kind="stable")[:k])


@pytest.mark.parametrize(("n", "dims", "k", "step"), [(400, 7, 20, 0.01), (400, 3, 5, 0.05), (30, 7, 20, 0.02)])
def test_the_neighbours_are_the_brute_force_k_nearest_along_a_walk(n, dims, k, step):
    rng = np.random.default_rng(n + dims + k)
    points = rng.uniform(0, 1, (n, dims))
    dut = NearestColumns(points, k)
    q = rng.uniform(0.3, 0.7, dims)
    for _ in range(300):
        q = q + step * rng.normal(size=dims)
        np.testing.assert_array_equal(dut(q), _brute(points, q, k))
    assert dut.calls == 300


def test_a_slow_query_is_answered_without_the_tree_and_a_jump_asks_it():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 1, (2000, 4))
    dut = NearestColumns(points, 10)
    q = np.full(4, 0.5)
    dut(q)
    for _ in range(50):
        q = q + 1e-4
        dut(q)
    assert dut.queries == 1  # 5e-3 from the first query: within the skin
    dut(q + 0.3)
    assert dut.queries == 2


def test_fewer_columns_than_neighbours_gives_them_all():
    points = np.arange(12.0).reshape(4, 3)
    dut = NearestColumns(points, 20)
    np.testing.assert_array_equal(dut(np.zeros(3)), [0, 1, 2, 3])
    np.testing.assert_array_equal(dut(np.full(3, 100.0)), [0, 1, 2, 3])
    assert dut.queries == 1


@pytest.mark.parametrize(
    ("points", "k", "message"),
    [(np.zeros((0, 3)), 3, "points: expected"), (np.zeros((5, 3)), 0, "k: expected"), (np.zeros(5), 2, "points")],
)
def test_bad_input_is_one_line_naming_the_field(points, k, message):
    with pytest.raises(ConfigError, match=message):
        NearestColumns(points, k)
