"""TactileSkin and TactileBinarizer: the paper's touch modality (section II-A, Eq. 4)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.perception.touch import TaxelTable, WindowFilter, blink, taxel_activation


class TactileSkin(LeafSystem):
    """Taxels on a hand (the iCub's: 60 fingertip taxels, 5 x 12 in iCubSkinGui order) and
    their mean pressure p.

    Every ``period`` s (default 0.02 s, the iCub skin's 50 Hz) each contact point the plant
    reports on one of the ``sensed_geometry`` (geometry id -> the table part it carries:
    "index", ..., "palm" for the iCub) is taken into the hand body's frame; a taxel is on
    (p_l = 1) when a contact point on its own part lies within its radius and presses
    with at least ``min_force`` N (default 0: any contact; the real skin's capacitive
    taxels need some pressure to respond).
    ``blink_probability`` flips each taxel per tick (seeded by ``seed`` and the tick number,
    so runs repeat bit for bit), as the real skin blinks. ``pressure`` is the mean of the
    taxels on ``pressure_parts`` (default: every part but the palm: the paper's p over the
    60 fingertip taxels).

    .. pydrake_system::

        name: TactileSkin
        input_ports:
        - contact_results
        - body_poses
        output_ports:
        - taxels
        - pressure

    Works with point contact (PointPairContactInfo); ``taxels`` has one entry per table row.
    """

    def __init__(
        self,
        table: TaxelTable,
        sensed_geometry: Mapping[GeometryId, str],
        hand_body_index: int,
        period: float = 0.02,
        blink_probability: float = 0.0,
        seed: int = 0,
        pressure_parts: Sequence[str] | None = None,
        min_force: float = 0.0,
    ):
        super().__init__()
        if not period > 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if not (np.isfinite(min_force) and min_force >= 0):
            raise ConfigError(f"min_force: expected >= 0 N, got {min_force!r}")
        self._min_force = float(min_force)
        if not 0 <= blink_probability < 0.5:
            raise ConfigError(f"blink_probability: expected in [0, 0.5), got {blink_probability!r}")
        parts = set(table.parts)
        unknown = sorted(set(sensed_geometry.values()) - parts)
        if unknown:
            raise ConfigError(f"sensed_geometry: parts {unknown} are not in the taxel table's {sorted(parts)}")
        missing = sorted(parts - set(sensed_geometry.values()))
        if missing:
            raise ConfigError(f"sensed_geometry: no geometry carries the taxel parts {missing}")
        self._table = table
        self._part_of_geometry = dict(sensed_geometry)
        self._hand_index = int(hand_body_index)
        chosen = [p for p in table.parts if p != "palm"] if pressure_parts is None else list(pressure_parts)
        self._pressure_mask = np.isin(np.asarray(table.parts), chosen)
        if not self._pressure_mask.any():
            raise ConfigError(f"pressure_parts: expected parts of the table {sorted(parts)}, got {chosen}")
        self._period = float(period)
        self._blink = float(blink_probability)
        self._seed = int(seed)
        L = len(table.parts)
        self._active = np.zeros(L, bool)
        self._contacts = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._state = self.DeclareDiscreteState(L + 1)  # [p_l (L), p]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("taxels", L, self._calc_taxels, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("pressure", 1, self._calc_pressure, prerequisites_of_calc=ticket)

    @property
    def period(self) -> float:
        return self._period

    @property
    def table(self) -> TaxelTable:
        return self._table

    def _update(self, context, discrete_state) -> None:
        results = self._contacts.Eval(context)
        points, parts = [], []
        X_HW = None
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            part = self._part_of_geometry.get(pair.id_A) or self._part_of_geometry.get(pair.id_B)
            if part is None:
                continue
            if self._min_force > 0 and np.linalg.norm(info.contact_force()) < self._min_force:
                continue
            if X_HW is None:
                X_HW = self._poses.Eval(context)[self._hand_index].inverse()
            points.append(X_HW.multiply(info.contact_point()))
            parts.append(part)
        active = taxel_activation(np.array(points).reshape(-1, 3), parts, self._table, out=self._active)
        if self._blink > 0:
            tick = int(round(context.get_time() / self._period))
            active = blink(active, self._blink, np.random.default_rng([self._seed, tick]))
        value = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        value[:-1] = active
        value[-1] = active[self._pressure_mask].mean()

    def _calc_taxels(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[:-1])

    def _calc_pressure(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-1:])


class TactileBinarizer(LeafSystem):
    """p~: the mean pressure filtered over ``window`` samples and thresholded to {0, 1}.

    Sampled every ``period`` s (the skin's rate) by the pure
    :class:`~drake_mmimit.perception.touch.WindowFilter`, whose buffer lives in this
    system's discrete state. The window (default 10 samples, 0.2 s) is long enough that
    independent blinking of taxels does not make a false touch, and short enough that a
    real press shows within 0.2 s.

    .. pydrake_system::

        name: TactileBinarizer
        input_ports:
        - pressure
        output_ports:
        - touch
        - filtered_pressure
    """

    def __init__(self, period: float = 0.02, window: int = 10, threshold: float = 0.1):
        super().__init__()
        if not period > 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self._filter = WindowFilter(window, threshold)
        self._B = self._filter.buffer_size
        self._input = self.DeclareVectorInputPort("pressure", 1)
        # [filter buffer (window + 1), filtered mean, touch]
        self._state = self.DeclareDiscreteState(self._B + 2)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("touch", 1, self._calc_touch, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("filtered_pressure", 1, self._calc_filtered, prerequisites_of_calc=ticket)

    def _update(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        mean = self._filter.push(x[: self._B], self._input.Eval(context)[0])
        x[self._B] = mean
        x[self._B + 1] = 1.0 if self._filter.is_on(mean) else 0.0

    def _calc_touch(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-1:])

    def _calc_filtered(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-2:-1])
