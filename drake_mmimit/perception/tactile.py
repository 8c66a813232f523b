"""TactileSkin and TactileBinarizer: the paper's touch modality (section II-A, Eq. 4)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from drake_mmimit.perception.touch import FINGERTIP_TAXELS, TaxelTable, WindowFilter, blink, taxel_activation

TIP_GEOMETRY_SUFFIX = "_tip_collision"
PALM_GEOMETRY = "palm_collision"


class TactileSkin(LeafSystem):
    """The 60 fingertip taxels (5 x 12, iCubSkinGui order) and their mean pressure p.

    Every ``period`` s (default 0.02 s, the iCub skin's 50 Hz) each contact point the plant
    reports on a fingertip (or, with ``include_palm``, the palm) is taken into the hand
    frame; a taxel is on (p_l = 1) when a contact point on its own part lies within its
    radius. ``blink_probability`` flips each taxel per tick (seeded by ``seed`` and the tick
    number, so runs repeat bit for bit), as the real skin blinks. ``pressure`` is the mean
    of the 60 fingertip taxels (the paper's p).

    .. pydrake_system::

        name: TactileSkin
        input_ports:
        - contact_results
        - body_poses
        output_ports:
        - taxels
        - pressure

    Works with point contact (PointPairContactInfo); ``taxels`` is 60 (or 108 with palm).
    """

    def __init__(
        self,
        plant,
        scene_graph,
        table: TaxelTable,
        hand_body_name: str = "hand",
        model_instance_name: str = "icub",
        period: float = 0.02,
        include_palm: bool = False,
        blink_probability: float = 0.0,
        seed: int = 0,
    ):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period: expected > 0 s, got {period!r}")
        if not 0 <= blink_probability < 0.5:
            raise ValueError(f"blink_probability: expected in [0, 0.5), got {blink_probability!r}")
        self._table = table.select(include_palm)
        instance = plant.GetModelInstanceByName(model_instance_name)
        hand = plant.GetBodyByName(hand_body_name, instance)
        self._hand_index = int(hand.index())
        inspector = scene_graph.model_inspector()
        parts = set(self._table.parts)
        self._part_of_geometry: dict = {}
        for gid in plant.GetCollisionGeometriesForBody(hand):
            name = inspector.GetName(gid).split("::")[-1]
            if name.endswith(TIP_GEOMETRY_SUFFIX):
                part = name[: -len(TIP_GEOMETRY_SUFFIX)]
            elif name == PALM_GEOMETRY:
                part = "palm"
            else:
                continue
            if part in parts:
                self._part_of_geometry[gid] = part
        missing = parts - set(self._part_of_geometry.values())
        if missing:
            raise ValueError(f"table: no collision geometry on {hand_body_name!r} for taxel parts {sorted(missing)}")
        self._period = float(period)
        self._blink = float(blink_probability)
        self._seed = int(seed)
        L = len(self._table.parts)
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
        value[-1] = active[:FINGERTIP_TAXELS].mean()

    def _calc_taxels(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[:-1])

    def _calc_pressure(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-1:])


class TactileBinarizer(LeafSystem):
    """p~: the mean pressure filtered over ``window`` samples and thresholded to {0, 1}.

    Sampled every ``period`` s (the skin's rate); the window (default 10 samples, 0.2 s)
    is long enough that independent blinking of taxels does not make a false touch, and
    short enough that a real press shows within 0.2 s.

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
            raise ValueError(f"period: expected > 0 s, got {period!r}")
        self._filter = WindowFilter(window, threshold)
        W = self._filter.window
        self._W = W
        self._input = self.DeclareVectorInputPort("pressure", 1)
        # [ring buffer (W), samples seen, filtered mean, touch]
        self._state = self.DeclareDiscreteState(W + 3)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("touch", 1, self._calc_touch, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("filtered_pressure", 1, self._calc_filtered, prerequisites_of_calc=ticket)

    def _update(self, context, discrete_state) -> None:
        W = self._W
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        seen = int(x[W])
        x[seen % W] = self._input.Eval(context)[0]
        seen += 1
        x[W] = seen
        n = min(seen, W)
        mean = x[:W].sum() / n if seen >= W else x[:n].sum() / n
        x[W + 1] = mean
        x[W + 2] = 1.0 if mean > self._filter.threshold else 0.0

    def _calc_touch(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-1:])

    def _calc_filtered(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).value()[-2:-1])
