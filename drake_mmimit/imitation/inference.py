"""Inference on a missing modality (paper section II-C): the pure core and its LeafSystem.

With modality m2 missing (e.g. the skin is dead) and m1 sensed (e.g. proprioception), the
measured change of m1 over one tick is compared with what the primitives did: the columns
of S_m1 near it (range search, kd-tree) give w = pinv(S~_m1) ds_m1, and the change of m2
is inferred as S~_m2 w; integrated over the ticks it is the inferred state of m2 (touch
clipped to [0, 1]). That is the paper's variant ("change"); the default with the skin dead is
the state inferred afresh each tick from the states babbling visited (:class:`StateInference`
over :class:`~drake_mmimit.imitation.state_inference.StateInferenceCore`), and
:class:`BlindEye` stands in for the eye's image point and depth from proprioception over a
stated stretch of the run.
"""

from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem
from scipy.spatial import cKDTree

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.search import ActiveRows
from drake_mmimit.imitation.state_inference import StateInferenceCore
from drake_mmimit.settings import NeighbourSettings, SearchSettings


class ModalityInferenceCore:
    """ds_m2 from ds_m1 by range search over the dataset (pure numpy/scipy).

    ``source``: modality -> rows (None for all) of the sensed modalities; ``target``: the
    missing one. ``settings``: radius or k nearest, and whether the return strokes count
    (they are the only samples of touch turning off when babbling starts off the keys).
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        source: Mapping[str, Sequence[int] | None],
        target: str,
        settings: SearchSettings | None = None,
    ):
        self.settings = settings or SearchSettings(NeighbourSettings(include_return=True))
        self.settings.validate()
        if self.settings.neighbours.near != "displacement":
            raise ConfigError(
                "inference.neighbours.near: expected 'displacement' (the change sensed is what is searched)"
            )
        if target in source:
            raise ConfigError(f"target: {target!r} cannot be inferred from itself")
        rows = ActiveRows(source).resolve(dataset)
        if target not in dataset.blocks:
            raise DatasetError(f"target: the dataset has no {target!r} (it has {dataset.modalities})")
        data = dataset.only_valid()
        S1 = np.vstack([data.blocks[m][r] for m, r in rows.items()])
        S2 = data.blocks[target]
        if self.settings.neighbours.include_return and data.A_return.shape[1]:
            S1 = np.hstack([S1, np.vstack([data.return_blocks[m][r] for m, r in rows.items()])])
            S2 = np.hstack([S2, data.return_blocks[target]])
        self.rows, self.target = rows, target
        self.S1, self.S2 = S1, S2
        self._tree = cKDTree(S1.T)

    def infer(self, ds_source: Sequence[float]) -> tuple[np.ndarray, int]:
        """(ds_target, neighbours) for the change ``ds_source`` (at the primitives' scale)."""
        ds = np.asarray(ds_source, float)
        if ds.shape != (self.S1.shape[0],):
            raise ConfigError(f"ds_source: expected {self.S1.shape[0]} values, got shape {ds.shape}")
        near = self.settings.neighbours
        if near.k_nearest > 0:
            _, idx = self._tree.query(ds, k=min(int(near.k_nearest), self.S1.shape[1]))
            idx = np.atleast_1d(idx)
        else:
            idx = np.array(self._tree.query_ball_point(ds, near.radius), dtype=int)
        if len(idx) == 0:
            return np.zeros(self.S2.shape[0]), 0
        w = np.linalg.pinv(self.S1[:, idx], rcond=self.settings.solve.rcond) @ ds
        return self.S2[:, idx] @ w, len(idx)


class ModalityInference(LeafSystem):
    """The inferred value of a missing modality (paper section II-C), every ``period`` s.

    Each tick, the change of the sensed modalities since the last tick is scaled to the
    primitives' half-stroke ((d/2) / period), the core infers the missing modality's
    change, scaled back, and adds it to the estimate, which starts at ``initial`` (the
    missing modality's last known value) and is clipped to [0, 1] (the normalised range).
    ``<target>_inferred`` is the estimate thresholded at 0.5 (touch is binary);
    ``<target>_estimate`` the estimate itself.

    .. pydrake_system::

        name: ModalityInference
        input_ports:
        - <modality> (each sensed source modality, in order)
        output_ports:
        - <target>_inferred
        - <target>_estimate
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        source: Mapping[str, Sequence[int] | None],
        target: str = "touch",
        settings: SearchSettings | None = None,
        period: float = 0.2,
        start: float = 0.0,
        initial: float | Sequence[float] = 0.0,
    ):
        super().__init__()
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self.core = ModalityInferenceCore(dataset, source, target, settings)
        self._scale = (dataset.duration / 2) / period
        self._inputs = []
        for name, rows in self.core.rows.items():
            self._inputs.append((self.DeclareVectorInputPort(name, dataset.blocks[name].shape[0]), np.array(rows)))
        m1 = self.core.S1.shape[0]
        m2 = self.core.S2.shape[0]
        self._m1, self._m2 = m1, m2
        self._s = np.zeros(m1)
        self._binary = np.zeros(m2)
        # [previous source (m1), estimate (m2), started flag]
        start_value = np.broadcast_to(np.asarray(initial, float), (m2,))
        self._state = self.DeclareDiscreteState(np.r_[np.zeros(m1), start_value, 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(period, start, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort(f"{target}_inferred", m2, self._calc_inferred, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(f"{target}_estimate", m2, self._calc_estimate, prerequisites_of_calc=ticket)

    def _update(self, context, discrete_state) -> None:
        k = 0
        for port, rows in self._inputs:
            self._s[k : k + len(rows)] = port.Eval(context)[rows]
            k += len(rows)
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        m1, m2 = self._m1, self._m2
        if x[-1] > 0.5:
            ds, _ = self.core.infer((self._s - x[:m1]) * self._scale)
            x[m1 : m1 + m2] = np.clip(x[m1 : m1 + m2] + ds / self._scale, 0.0, 1.0)
        x[:m1] = self._s
        x[-1] = 1.0

    def _calc_inferred(self, context, output) -> None:
        x = context.get_discrete_state(self._state).value()
        np.greater(x[self._m1 : self._m1 + self._m2], 0.5, out=self._binary, casting="unsafe")
        output.SetFromVector(self._binary)

    def _calc_estimate(self, context, output) -> None:
        x = context.get_discrete_state(self._state).value()
        output.SetFromVector(x[self._m1 : self._m1 + self._m2])


class StateInference(LeafSystem):
    """The state of a missing modality inferred from the sensed ones (paper II-C: "infer the
    state s_m2 given s_m1"), afresh whenever it is read, by ``core`` over babbled states.
    ``<target>_estimate`` is the core's value; ``<target>_inferred`` that value, binarised when
    ``binary`` (touch) against blinking as the skin's own touch is (section II-A): on above 0.5,
    and once on, off only below ``release`` (the last binary value is kept every ``period`` s
    from ``start``).

    .. pydrake_system::

        name: StateInference
        input_ports:
        - <modality> (each sensed source modality, in order)
        output_ports:
        - <target>_inferred
        - <target>_estimate
    """

    def __init__(
        self,
        core: StateInferenceCore,
        sizes: Mapping[str, int],
        target: str,
        binary: bool,
        period: float = 0.2,
        start: float = 0.0,
        release: float = 0.2,
    ):
        super().__init__()
        total = sum(int(n) for n in sizes.values())
        if total != core.S1.shape[0]:
            raise ConfigError(f"sizes: expected {core.S1.shape[0]} source rows (the core's), got {total}")
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if not 0.0 <= release <= 0.5:
            raise ConfigError(f"release: expected a probability in [0, 0.5], got {release!r}")
        self.core, self.binary, self.release = core, bool(binary), float(release)
        self._inputs = [self.DeclareVectorInputPort(name, int(n)) for name, n in sizes.items()]
        self._s = np.zeros(total)
        m2 = core.S2.shape[0]
        self._last = self.DeclareDiscreteState(m2)  # the binary value at the last tick
        if self.binary:
            self.DeclarePeriodicDiscreteUpdateEvent(period, start, self._keep)
        self.DeclareVectorOutputPort(f"{target}_inferred", m2, self._calc_inferred)
        self.DeclareVectorOutputPort(f"{target}_estimate", m2, self._calc_estimate)

    def _estimate(self, context) -> np.ndarray:
        k = 0
        for port in self._inputs:
            v = port.Eval(context)
            self._s[k : k + len(v)] = v
            k += len(v)
        return self.core.infer(self._s)

    def _binary(self, context) -> np.ndarray:
        value = self._estimate(context)
        last = context.get_discrete_state(self._last).value()
        return ((value > 0.5) | ((last > 0.5) & (value > self.release))).astype(float)

    def _keep(self, context, discrete_state) -> None:
        discrete_state.get_mutable_vector(self._last).SetFromVector(self._binary(context))

    def _calc_inferred(self, context, output) -> None:
        output.SetFromVector(self._binary(context) if self.binary else self._estimate(context))

    def _calc_estimate(self, context, output) -> None:
        output.SetFromVector(self._estimate(context))


class BlindEye(LeafSystem):
    """An eye blind over stated stretches of time: its frames dropped there, the
    visual modalities it senses are inferred from proprioception instead (paper II-C), by a
    local linear map over the babbled states (``core``: proprioception -> the visual rows,
    stacked in the order of ``visual``), anchored on the last frame seen: every ``period`` s
    outside the stretches the eye's senses and the posture are kept (when the eye saw the
    marker), and inside, the inferred value is the kept one moved by the map's change from the
    kept posture to the current one (the map's offset from the eye, a few pixels away from the
    babbled states, cancels). Outside the stretches it passes the eye's senses and their
    validity through; inside, it gives the inferred ones, valid. ``<m>_inferred`` is the
    inference at every time (to compare with what the eye rendered); ``blind`` is 1 inside.
    ``stretches``: (start, end) pairs in s of simulated time.

    .. pydrake_system::

        name: BlindEye
        input_ports:
        - proprioception
        - <m> (each visual modality, in order)
        - <m>_valid
        output_ports:
        - <m> (each visual modality)
        - <m>_valid
        - <m>_inferred
        - blind
    """

    def __init__(
        self,
        core: StateInferenceCore,
        joints: int,
        visual: Mapping[str, int],
        stretches: Sequence[tuple[float, float]],
        period: float = 0.05,
    ):
        super().__init__()
        if core.S1.shape[0] != joints or core.S2.shape[0] != sum(visual.values()):
            raise ConfigError(
                f"core: expected proprioception ({joints}) -> the visual rows ({sum(visual.values())}), "
                f"got {core.S1.shape[0]} -> {core.S2.shape[0]}"
            )
        spans = np.asarray(stretches, float).reshape(-1, 2)
        if not (np.all(np.isfinite(spans)) and np.all(spans[:, 1] > spans[:, 0])):
            raise ConfigError(f"stretches: expected (start, end) pairs with end > start (s), got {stretches!r}")
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self.core, self.stretches = core, spans
        self._J, self._M = int(joints), core.S2.shape[0]
        self._q = self.DeclareVectorInputPort("proprioception", joints)
        self._rows = {}
        k = 0
        for name, n in visual.items():
            sensed = self.DeclareVectorInputPort(name, n)
            valid = self.DeclareVectorInputPort(f"{name}_valid", 1)
            self._rows[name] = (slice(k, k + n), sensed, valid)
            k += n
        # [the last frame's visual rows (M), the posture then (J), kept flag]
        self._anchor = self.DeclareDiscreteState(self._M + self._J + 1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._keep)
        self._v = np.zeros(self._M)
        for name, n in visual.items():
            self.DeclareVectorOutputPort(name, n, lambda c, o, name=name: self._calc(c, o, name))
            self.DeclareVectorOutputPort(f"{name}_valid", 1, lambda c, o, name=name: self._calc_valid(c, o, name))
            self.DeclareVectorOutputPort(
                f"{name}_inferred", n, lambda c, o, name=name: o.SetFromVector(self._inferred(c)[self._rows[name][0]])
            )
        self.DeclareVectorOutputPort("blind", 1, lambda c, o: o.SetFromVector([float(self.blind_at(c.get_time()))]))

    def blind_at(self, t: float) -> bool:
        """Whether the eye is blind at time ``t`` (s)."""
        return bool(np.any((self.stretches[:, 0] <= t) & (t < self.stretches[:, 1])))

    def _keep(self, context, discrete_state) -> None:
        if self.blind_at(context.get_time()):
            return
        for rows, sensed, valid in self._rows.values():
            if valid.Eval(context)[0] < 0.5:
                return
            self._v[rows] = sensed.Eval(context)
        if not np.all(np.isfinite(self._v)):
            return
        x = discrete_state.get_mutable_vector(self._anchor).get_mutable_value()
        x[: self._M] = self._v
        x[self._M : -1] = self._q.Eval(context)
        x[-1] = 1.0

    def _inferred(self, context) -> np.ndarray:
        q = self._q.Eval(context)
        value = self.core.infer(q)
        x = context.get_discrete_state(self._anchor).value()
        if x[-1] > 0.5:  # moved from the last frame seen by the map's change since
            value = x[: self._M] + value - self.core.infer(x[self._M : -1])
        return value

    def _calc(self, context, output, name: str) -> None:
        if self.blind_at(context.get_time()):
            output.SetFromVector(self._inferred(context)[self._rows[name][0]])
        else:
            output.SetFromVector(self._rows[name][1].Eval(context))

    def _calc_valid(self, context, output, name: str) -> None:
        blind = self.blind_at(context.get_time())
        output.SetFromVector([1.0] if blind else self._rows[name][2].Eval(context))
