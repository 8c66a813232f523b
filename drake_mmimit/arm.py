"""The arm's velocity-command interface, as the iCub's velocity control mode behaves.

The paper drives the arm with joint velocity commands (section II-A, Eq. 1; section II-B,
v*). The real robot integrates each command into its position reference, keeps it inside
the joint limits, and stops a joint that receives no new command within 100 ms.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError


class JointVelocityInterface(LeafSystem):
    """Velocity command -> desired state of the arm's PD-controlled actuators.

    Every ``period`` seconds the command is clamped to ``velocity_limit`` and integrated
    into the desired position q_d, which is clamped to the joint limits and kept within
    ``max_following_error`` of the measured position (so q_d cannot run away from a
    finger held by a key's hard stop). A command older than ``timeout`` (judged by the
    ``command_timestamp`` input: the time its sender last sent it) is treated as zero, as
    the real iCub does after 100 ms; with ``command_timestamp`` unconnected the command is
    taken as continuously streamed. An unconnected ``velocity`` is zero.
    Locked joints (a broken joint) keep their initial desired position whatever the
    command. q_d starts at the measured position (an initialization event).

    .. pydrake_system::

        name: JointVelocityInterface
        input_ports:
        - velocity
        - command_timestamp
        - state
        output_ports:
        - desired_state
        - velocity_commanded

    Units: rad, rad/s, s. ``desired_state`` = [q_d, v_d] (2J); ``velocity_commanded`` is
    the command as applied at the last tick (J): after the timeout, the velocity limit and
    the locks, as Drake's drivers echo their ``*_commanded`` values. Both are published
    from discrete state (no direct feedthrough).
    """

    def __init__(
        self,
        lower: Sequence[float],
        upper: Sequence[float],
        velocity_limit: Sequence[float] | float,
        period: float = 0.005,
        timeout: float = 0.1,
        locked: Sequence[bool] | None = None,
        max_following_error: float = np.deg2rad(10.0),
    ):
        super().__init__()
        self._lower = np.asarray(lower, dtype=float).copy()
        self._upper = np.asarray(upper, dtype=float).copy()
        J = len(self._lower)
        if self._upper.shape != (J,) or np.any(self._upper < self._lower):
            raise ConfigError(f"upper: expected {J} joint upper limits >= lower limits, got {upper!r}")
        self._vmax = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (J,)).copy()
        if np.any(self._vmax <= 0):
            raise ConfigError(f"velocity_limit: expected > 0, got {velocity_limit!r}")
        if period <= 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if timeout <= 0:
            raise ConfigError(f"timeout: expected > 0 s, got {timeout!r}")
        self._locked = np.zeros(J, dtype=bool) if locked is None else np.asarray(locked, dtype=bool).copy()
        if self._locked.shape != (J,):
            raise ConfigError(f"locked: expected {J} booleans, got {locked!r}")
        self._free = ~self._locked
        self._J = J
        self._period = float(period)
        self._timeout = float(timeout)
        self._max_err = float(max_following_error)
        self._v = np.zeros(J)
        self._q_new = np.zeros(J)
        self._lo = np.zeros(J)
        self._hi = np.zeros(J)

        self._command = self.DeclareVectorInputPort("velocity", J)
        self._stamp = self.DeclareVectorInputPort("command_timestamp", 1)
        self._state = self.DeclareVectorInputPort("state", 2 * J)
        self._xd = self.DeclareDiscreteState(2 * J)
        self._applied = self.DeclareDiscreteState(J)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclareStateOutputPort("desired_state", self._xd)
        self.DeclareStateOutputPort("velocity_commanded", self._applied)

    @property
    def locked(self) -> np.ndarray:
        """(J,) which joints are braked (a copy)."""
        return self._locked.copy()

    @property
    def period(self) -> float:
        return self._period

    def _initialize(self, context, discrete_state) -> None:
        x = self._state.Eval(context)
        q = np.clip(x[: self._J], self._lower, self._upper)
        xd = discrete_state.get_mutable_vector(self._xd)
        xd.SetFromVector(np.concatenate([q, np.zeros(self._J)]))

    def _update(self, context, discrete_state) -> None:
        J = self._J
        q_d = context.get_discrete_state(self._xd).value()[:J]
        q = self._state.Eval(context)[:J]
        v = self._v
        if self._command.HasValue(context):
            v[:] = self._command.Eval(context)
            if self._stamp.HasValue(context):
                age = context.get_time() - self._stamp.Eval(context)[0]
                if age > self._timeout + 1e-9:
                    v[:] = 0.0
        else:
            v[:] = 0.0
        np.clip(v, -self._vmax, self._vmax, out=v)
        v[self._locked] = 0.0
        discrete_state.get_mutable_vector(self._applied).SetFromVector(v)
        q_new = self._q_new
        np.multiply(v, self._period, out=q_new)
        q_new += q_d
        np.subtract(q, self._max_err, out=self._lo)
        np.add(q, self._max_err, out=self._hi)
        np.maximum(self._lo, self._lower, out=self._lo)
        np.minimum(self._hi, self._upper, out=self._hi)
        # Free joints: within the limits and near the measured position; locked: held.
        q_new[self._free] = np.clip(q_new[self._free], self._lo[self._free], self._hi[self._free])
        q_new[self._locked] = q_d[self._locked]
        xd = discrete_state.get_mutable_vector(self._xd).get_mutable_value()
        np.subtract(q_new, q_d, out=xd[J:])
        xd[J:] /= self._period
        xd[:J] = q_new


def MakeJointVelocityInterface(plant, model_instance, **kwargs) -> JointVelocityInterface:
    """A JointVelocityInterface with the limits of ``model_instance``'s 1-dof joints."""
    idx = [
        plant.get_joint(j).position_start()
        for j in plant.GetJointIndices(model_instance)
        if plant.get_joint(j).num_positions() == 1
    ]
    lo = plant.GetPositionLowerLimits()[idx]
    hi = plant.GetPositionUpperLimits()[idx]
    kwargs.setdefault("velocity_limit", plant.GetVelocityUpperLimits()[idx])
    return JointVelocityInterface(lo, hi, **kwargs)
