"""Several vector output ports logged together at one period, read back by name
(Drake's Multiplexer and VectorLogSink).

A log records on its own periodic event only: not on the forced publishes a Simulator makes
at every step when ``SimulatorConfig.publish_every_time_step`` is set, nor at initialisation,
so that its samples (what a run counts as its ticks) are the same whatever the simulator
publishes."""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Real

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, OutputPort, TriggerType
from pydrake.systems.primitives import Multiplexer, VectorLogSink

from drake_mmimit.errors import ConfigError
from drake_mmimit.naming import add_named


class PortLog:
    """One Multiplexer and one VectorLogSink for ``ports`` (name -> OutputPort), sampled every
    ``period`` s from t = 0 (its periodic event only)."""

    def __init__(self, builder: DiagramBuilder, name: str, ports: Mapping[str, OutputPort], period: float):
        if not (isinstance(period, Real) and period > 0):
            raise ConfigError(f"{name}: expected a log period > 0 s, got {period!r}")
        self.names = list(ports)
        sizes = [ports[n].size() for n in self.names]
        self._cuts = np.cumsum([0, *sizes])
        mux = add_named(builder, f"{name}_mux", Multiplexer(sizes))
        for i, n in enumerate(self.names):
            builder.Connect(ports[n], mux.get_input_port(i))
        self._sink = add_named(
            builder,
            name,
            VectorLogSink(int(self._cuts[-1]), publish_triggers={TriggerType.kPeriodic}, publish_period=period),
        )
        builder.Connect(mux.get_output_port(), self._sink.get_input_port())

    def read(self, root_context: Context) -> dict[str, np.ndarray]:
        """``time`` (T,) and each port's samples (T, size)."""
        log = self._sink.FindLog(root_context)
        data = log.data().T
        out = {"time": log.sample_times().copy()}
        for n, a, b in zip(self.names, self._cuts[:-1], self._cuts[1:], strict=True):
            out[n] = data[:, a:b].copy()
        return out
