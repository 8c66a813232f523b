import pytest

from drake_mmimit.scenario import Scenario


@pytest.fixture
def scenario() -> Scenario:
    return Scenario()
