"""HandTracker: the paper's visual modality (section II-A, "Vision data") as a LeafSystem."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_mmimit.perception.optical_flow import (
    FlowTracker,
    FlowTrackerConfig,
    FlowTrackerState,
    normalise,
    track_video,
)

__all__ = ["HandTracker", "FlowTrackerConfig", "track_video"]


class HandTracker(LeafSystem):
    """Centre of the hand in the image, from OpenCV optical flow, normalised to [0, 1]^2.

    Every ``period`` seconds (default 1/15 s) it reads ``color_image`` (this is what makes
    the camera render: nothing else should read the image), steps the pure
    :class:`~drake_mmimit.perception.optical_flow.FlowTracker` and publishes from state:
    ``hand_position`` = centre of the tracked features / (width, height) (paper: "the
    average of the feature points found by using the OpenCV optical flow algorithm",
    normalised "according to the frame dimensions"), ``num_features`` and ``valid``
    (1 when at least ``min_features`` features were tracked; when 0 the last position is
    held). A wrong-sized or wrong-typed image sets ``valid`` to 0 and keeps running.

    .. pydrake_system::

        name: HandTracker
        input_ports:
        - color_image
        output_ports:
        - hand_position
        - num_features
        - valid
        - features

    ``features`` is the (N, 2) pixel array of the features kept at the last tick.
    """

    def __init__(self, width: int, height: int, period: float = 1.0 / 15.0, config: FlowTrackerConfig | None = None):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period: expected > 0 s, got {period!r}")
        self._core = FlowTracker(width, height, config)
        self._size = np.array([width, height], float)
        self._period = float(period)
        self._image = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        self._track_state = self.DeclareAbstractState(AbstractValue.Make(FlowTrackerState()))
        self._features = self.DeclareAbstractState(AbstractValue.Make(np.zeros((0, 2), np.float32)))
        # [x, y (normalised), num_features, valid]; starts invalid at the image centre.
        self._out = self.DeclareDiscreteState(np.array([0.5, 0.5, 0.0, 0.0]))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._out)}
        self.DeclareVectorOutputPort("hand_position", 2, self._calc_position, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("num_features", 1, self._calc_count, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid, prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "features",
            lambda: AbstractValue.Make(np.zeros((0, 2), np.float32)),
            self._calc_features,
            prerequisites_of_calc={self.abstract_state_ticket(self._features)},
        )

    @property
    def period(self) -> float:
        return self._period

    def _update(self, context, state) -> EventStatus:
        image = self._image.Eval(context)
        frame = getattr(image, "data", None)
        previous: FlowTrackerState = context.get_abstract_state(self._track_state).get_value()
        new_state, result = self._core.step(previous, frame)
        # The port value is a view into the renderer's buffer: the core keeps its own copy
        # (the gray frame it made), never the view.
        state.get_mutable_abstract_state(self._track_state).set_value(new_state)
        state.get_mutable_abstract_state(self._features).set_value(result.points.copy())
        out = state.get_mutable_discrete_state(self._out)
        if np.all(np.isfinite(result.centre_px)):
            xy = normalise(result.centre_px, *self._size)
        else:
            xy = context.get_discrete_state(self._out).value()[:2]
        out.SetFromVector(np.array([xy[0], xy[1], result.num_features, float(result.valid)]))
        return EventStatus.Succeeded()

    def _calc_position(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._out).value()[:2])

    def _calc_count(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._out).value()[2:3])

    def _calc_valid(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._out).value()[3:4])

    def _calc_features(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self._features).get_value())
