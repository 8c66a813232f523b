import pytest

from drake_mmimit.pipelines import harness
from drake_mmimit.scenario import Scenario


@pytest.fixture
def scenario() -> Scenario:
    return Scenario()


@pytest.fixture
def no_simulation(monkeypatch):
    """Fails the test if a run is built: bad input must be refused before any work."""

    def refuse(*args, **kwargs):
        raise AssertionError("a simulation was built for bad input")

    monkeypatch.setattr(harness.Simulator, "__init__", refuse)
