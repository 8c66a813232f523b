"""PortLog: the ports it logs, at its own period, whatever the simulator publishes."""

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from drake_mmimit.errors import ConfigError
from drake_mmimit.logs import PortLog


def _logged(config: SimulatorConfig) -> dict[str, np.ndarray]:
    """A constant through a hold updated every 10 ms (so that the simulator steps at 100 Hz),
    logged with the constant itself every 0.1 s for 1 s."""
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource([1.0, 2.0]))
    hold = builder.AddSystem(ZeroOrderHold(0.01, 2))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    log = PortLog(builder, "log", {"held": hold.get_output_port(), "first": source.get_output_port()}, 0.1)
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(config, simulator)
    simulator.AdvanceTo(1.0)
    return log.read(simulator.get_context())


def test_a_log_counts_its_own_samples_when_the_simulator_publishes_every_step():
    alone = _logged(SimulatorConfig())
    assert np.allclose(alone["time"], np.arange(11) * 0.1)
    assert alone["held"].shape == (11, 2) and alone["first"].shape == (11, 2)
    logged = _logged(SimulatorConfig(publish_every_time_step=True))  # a forced publish at each of ~100 steps
    assert sorted(logged) == sorted(alone)
    assert all(np.array_equal(logged[k], alone[k]) for k in alone)


def test_a_log_period_not_above_zero_is_refused_in_one_line():
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource([1.0]))
    with pytest.raises(ConfigError, match=r"^press_log: expected a log period > 0 s, got 0.0$"):
        PortLog(builder, "press_log", {"x": source.get_output_port()}, 0.0)
    assert builder.GetSystems() == [source]  # refused before anything is added
