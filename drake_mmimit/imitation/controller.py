"""RangeSearchImitationController: the paper's multimodal imitation (section II-B) as a
LeafSystem around the pure core :class:`~drake_mmimit.imitation.search.RangeSearchImitation`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.search import ActiveRows, RangeSearchImitation
from drake_mmimit.settings import SearchSettings


class RangeSearchImitationController(LeafSystem):
    """Velocity commands v* that move every active modality towards its reference.

    Every ``period`` s (default 0.2 s, the paper's 5 Hz) from ``start``: the wanted
    displacement e = reference - state on the active rows (``rows``: modality -> row
    indices of its block, None for all), a range search of the dataset's S around e, w =
    pinv(S~) e and v* = A~ w (d/2) / period, held until the next tick. A void search (no
    neighbour) commands zero and is counted. A tick where a ``<modality>_valid`` input
    reads 0 (e.g. the tracker lost the hand) commands zero and is counted as skipped.
    The command is re-stamped every ``send_period`` s (default 0.05 s), as a robot module
    streams it, so that a velocity interface with a 100 ms timeout keeps it. With the
    jacobian solver's ``posture_gain``, the posture at the first tick (all proprioception
    rows) is kept in state and the null-space pull aims at it. With ``hold_in_contact``, a
    tick where touch is sensed and its reference is 1 commands zero (holds the key).

    .. pydrake_system::

        name: RangeSearchImitationController
        input_ports:
        - <modality> (the sensed value, one per active modality, in order)
        - <modality>_reference (its reference on the active rows)
        - <modality>_valid (for the modalities in ``validity``)
        output_ports:
        - velocity
        - command_timestamp
        - num_neighbours
        - void_searches
        - skipped_ticks

    ``velocity`` and ``command_timestamp`` have the names of the station's inputs
    (``icub.velocity``, ``icub.command_timestamp``), like the BabblingSource's. Units: the
    dataset's normalised spaces in, rad/s out.
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        rows: Mapping[str, Sequence[int] | None],
        settings: SearchSettings | None = None,
        period: float = 0.2,
        send_period: float = 0.05,
        start: float = 0.0,
        validity: Sequence[str] = (),
    ):
        super().__init__()
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if not (np.isfinite(send_period) and 0 < send_period <= period):
            raise ConfigError(f"send_period: expected in (0, period = {period}] s, got {send_period!r}")
        if not start >= 0:
            raise ConfigError(f"start: expected >= 0 s, got {start!r}")
        self.core = RangeSearchImitation(dataset, ActiveRows(rows), settings, scale=(dataset.duration / 2) / period)
        unknown = [v for v in validity if v not in self.core.rows]
        if unknown:
            raise ConfigError(f"validity: {unknown} are not active modalities {list(self.core.rows)}")
        self._period = float(period)
        J = self.core.J
        self._J = J
        self._sensed = []
        self._references = []
        for name, idx in self.core.rows.items():
            size = dataset.blocks[name].shape[0]
            rows = slice(None) if list(idx) == list(range(size)) else np.array(idx)  # a slice copies nothing
            self._sensed.append((self.DeclareVectorInputPort(name, size), rows, len(idx)))
            self._references.append(self.DeclareVectorInputPort(f"{name}_reference", len(idx)))
        self._valid = [self.DeclareVectorInputPort(f"{v}_valid", 1) for v in validity]
        self._e = np.zeros(self.core.M)
        self._posture = self.core.settings.posture_gain > 0
        if self._posture and ("proprioception" not in self.core.rows or dataset.blocks["proprioception"].shape[0] != J):
            raise ConfigError("posture_gain: expected proprioception of every joint among the active modalities")
        names = list(self.core.rows)
        self._proprioception = self._sensed[names.index("proprioception")][0] if "proprioception" in names else None
        self._hold = self.core.settings.hold_in_contact
        if self._hold and "touch" not in names:
            raise ConfigError("hold_in_contact: expected touch among the active modalities")
        self._touch = (
            (self._sensed[names.index("touch")][0], self._references[names.index("touch")]) if self._hold else None
        )
        # [v (J), stamp, neighbours, void searches, skipped ticks, start posture (J), posture kept]
        self._state = self.DeclareDiscreteState(2 * J + 5)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, start, self._solve)
        self.DeclarePeriodicDiscreteUpdateEvent(send_period, start, self._send)
        ticket = {self.discrete_state_ticket(self._state)}
        for name, a, b in (
            ("velocity", 0, J),
            ("command_timestamp", J, J + 1),
            ("num_neighbours", J + 1, J + 2),
            ("void_searches", J + 2, J + 3),
            ("skipped_ticks", J + 3, J + 4),
        ):
            self.DeclareVectorOutputPort(name, b - a, self._slice_output(a, b), prerequisites_of_calc=ticket)

    @property
    def period(self) -> float:
        return self._period

    def _slice_output(self, a: int, b: int):
        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(self._state).value()[a:b])

        return calc

    def wanted_displacement(self, context) -> np.ndarray:
        """e = reference - state on the active rows, at ``context``."""
        k = 0
        for (sensed, rows, n), reference in zip(self._sensed, self._references, strict=True):
            np.subtract(reference.Eval(context), sensed.Eval(context)[rows], out=self._e[k : k + n])
            k += n
        return self._e

    def _solve(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        J = self._J
        if not all(port.Eval(context)[0] > 0.5 for port in self._valid):
            x[:J] = 0.0
            x[J + 1] = 0.0
            x[J + 3] += 1.0
            return
        if self._hold:
            sensed, reference = self._touch
            if sensed.Eval(context)[0] > 0.5 and reference.Eval(context)[0] > 0.5:
                x[:J] = 0.0  # the key is down where it should be: hold it
                return
        posture_error = None
        if self._posture:
            s = self._proprioception.Eval(context)
            if x[2 * J + 4] < 0.5:
                x[J + 4 : 2 * J + 4] = s
                x[2 * J + 4] = 1.0
            posture_error = x[J + 4 : 2 * J + 4] - s
        result = self.core.command(self.wanted_displacement(context), posture_error)
        x[:J] = result.command
        x[J + 1] = result.neighbours
        if result.void:
            x[J + 2] += 1.0

    def _send(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        x[self._J] = context.get_time()
