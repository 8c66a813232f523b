import pytest

from drake_mmimit.station import Scenario


@pytest.fixture
def scenario() -> Scenario:
    return Scenario()
