"""BabblingSource: the paper's exploration phase (section II-A, Eq. 1) as a LeafSystem."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.primitives import ActuationPrimitives


class BabblingSource(LeafSystem):
    """Velocity commands of the actuation primitives (Eq. 1), sent like a robot module.

    Every ``send_period`` s from the first t0 (a divisor of d/2, so that every primitive
    boundary is a tick) the command of Eq. 1 is computed into state and published: +v_i on
    [t0_i, t0_i + d/2), -v_i on [t0_i + d/2, t0_i + d), zero before and after. While
    babbling it stamps each command (``command_timestamp``), so a velocity interface with
    a timeout stops the arm once babbling ends; ``primitive_index`` is i (or -1).

    .. pydrake_system::

        name: BabblingSource
        output_ports:
        - velocity
        - command_timestamp
        - primitive_index

    The output names match the station's inputs (``icub.velocity``,
    ``icub.command_timestamp``), so either this source or the imitation controller plugs in.
    """

    def __init__(self, primitives: ActuationPrimitives, send_period: float = 0.05):
        super().__init__()
        half = primitives.duration / 2
        ticks = half / send_period if send_period > 0 else 0
        if not send_period > 0 or abs(ticks - round(ticks)) > 1e-9 * max(1.0, ticks):
            raise ConfigError(
                f"send_period: expected a divisor of d/2 = {half} s (see send_period_for), got {send_period}"
            )
        self._p = primitives
        self._period = float(send_period)
        J = primitives.J
        self._J = J
        # [v (J), stamp, primitive index]
        initial = np.r_[np.zeros(J), 0.0, -1.0]
        self._state = self.DeclareDiscreteState(initial)
        # Ticks from the first t0 on: every boundary t0_i + k d/2 is a tick. Before it the
        # source sends nothing (the arm holds still, as with a zero command).
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, primitives.start, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("velocity", J, self._calc_v, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("command_timestamp", 1, self._calc_stamp, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("primitive_index", 1, self._calc_index, prerequisites_of_calc=ticket)

    @property
    def primitives(self) -> ActuationPrimitives:
        return self._p

    @property
    def send_period(self) -> float:
        return self._period

    def _update(self, context, discrete_state) -> None:
        t = context.get_time()
        # Snap to the tick grid so that boundaries are decided exactly.
        start = self._p.start
        t_tick = start + round((t - start) / self._period) * self._period
        i, sign = self._p.phase(t_tick)
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        if i >= 0:
            x[: self._J] = sign * self._p.magnitudes[i]
            x[self._J] = t
        else:
            x[: self._J] = 0.0
        x[self._J + 1] = i

    def _calc_v(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[: self._J])

    def _calc_stamp(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[self._J : self._J + 1])

    def _calc_index(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[self._J + 1 :])
