import numpy as np
import pytest

from drake_mmimit.station import Scenario


@pytest.fixture
def scenario() -> Scenario:
    return Scenario()


def deg(x):
    return np.deg2rad(np.asarray(x, dtype=float))
