"""HandTracker: the paper's visual modality (section II-A, "Vision data") as a LeafSystem;
FingertipTracker: the playing fingertip's marker beside it; PixelNoise: the eye's sensor noise."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_mmimit.errors import ConfigError
from drake_mmimit.perception.marker import MarkerConfig, MarkerState, carried_point, step_marker
from drake_mmimit.perception.noise import PixelNoiseTable, tick_rng
from drake_mmimit.perception.optical_flow import (
    FlowTracker,
    FlowTrackerConfig,
    FlowTrackerState,
    normalise,
    normalise_orientation,
)


def _check_ticks(period: float, offset: float) -> None:
    """A tracker's ticks, at ``offset`` + k ``period``: refused in one line when unusable."""
    if not period > 0:
        raise ConfigError(f"period: expected > 0 s, got {period!r}")
    if not 0 <= offset < period:
        raise ConfigError(f"offset: expected in [0, period = {period}) s, got {offset!r}")


class HandTracker(LeafSystem):
    """Centre of the hand in the image, from OpenCV optical flow, normalised to [0, 1]^2.

    Every ``period`` seconds (default 1/15 s) it reads ``color_image`` (this is what makes
    the camera render: nothing else should read the image), steps the pure
    :class:`~drake_mmimit.perception.optical_flow.FlowTracker` and publishes from state:
    ``hand_position`` = centre of the tracked features / (width, height) (paper: "the
    average of the feature points found by using the OpenCV optical flow algorithm",
    normalised "according to the frame dimensions"), ``num_features`` and ``valid``
    (1 when at least ``min_features`` features were tracked; when 0 the last position is
    held). All four outputs are read from the one state the core carries. Its ticks are at
    ``offset`` + k ``period`` (a reader ticking at k ``period`` reads the frame taken
    ``period`` - ``offset`` before; see ``exploration.tracker_period``). A wrong-sized
    or wrong-typed image sets ``valid`` to 0 and keeps running.

    .. pydrake_system::

        name: HandTracker
        input_ports:
        - color_image
        output_ports:
        - hand_position
        - num_features
        - valid
        - features
        - hand_orientation

    ``features`` is the (N, 2) pixel array of the features kept at the last tick;
    ``hand_orientation`` the principal axis of the hand's colour region, angle / pi + 1/2
    in [0, 1] (an improvement beside the paper's centre: it says how the hand is turned,
    which decides where the fingertips are).
    """

    def __init__(
        self,
        width: int,
        height: int,
        period: float = 1.0 / 15.0,
        config: FlowTrackerConfig | None = None,
        offset: float = 0.0,
    ):
        super().__init__()
        _check_ticks(period, offset)
        self._core = FlowTracker(width, height, config)
        self._size = np.array([width, height], float)
        self._period = float(period)
        self._image = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        # The only state: the flow core's. It starts invalid at the image centre.
        initial = FlowTrackerState(centre=self._size / 2.0)
        self._track_state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, float(offset), self._update)
        ticket = {self.abstract_state_ticket(self._track_state)}
        self.DeclareVectorOutputPort("hand_position", 2, self._calc_position, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("num_features", 1, self._calc_count, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid, prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "features",
            lambda: AbstractValue.Make(np.zeros((0, 2), np.float32)),
            self._calc_features,
            prerequisites_of_calc=ticket,
        )
        self.DeclareVectorOutputPort("hand_orientation", 1, self._calc_orientation, prerequisites_of_calc=ticket)

    @property
    def period(self) -> float:
        return self._period

    def _tracked(self, context) -> FlowTrackerState:
        return context.get_abstract_state(self._track_state).get_value()

    def _update(self, context, state) -> EventStatus:
        frame = getattr(self._image.Eval(context), "data", None)
        # The port value is a view into the renderer's buffer: the core keeps only the gray
        # frame it makes from it, never the view. A new state object each tick (no aliasing
        # between cloned contexts).
        new_state, _ = self._core.step(self._tracked(context), frame)
        state.get_mutable_abstract_state(self._track_state).set_value(new_state)
        return EventStatus.Succeeded()

    def _calc_orientation(self, context, output) -> None:
        output.SetAtIndex(0, normalise_orientation(self._tracked(context).orientation))

    def _calc_position(self, context, output) -> None:
        output.SetFromVector(normalise(self._tracked(context).centre, *self._size))

    def _calc_count(self, context, output) -> None:
        points = self._tracked(context).points
        output.SetAtIndex(0, 0 if points is None else len(points))

    def _calc_valid(self, context, output) -> None:
        output.SetAtIndex(0, float(self._tracked(context).valid))

    def _calc_features(self, context, output) -> None:
        points = self._tracked(context).points
        output.set_value(np.zeros((0, 2), np.float32) if points is None else points)


class FingertipTracker(LeafSystem):
    """The playing fingertip's place in the image, normalised to [0, 1]^2, from its colour
    marker (:mod:`drake_mmimit.perception.marker`), and its depth from the eye: senses beside
    the hand's centre.

    Every ``period`` s it reads ``color_image`` (at the HandTracker's ticks the camera
    renders once for both) and finds the marker, and ``depth_image`` (when connected) for its
    depth: the median of the eye's depth (m, along the optical axis) at the marker's pixels,
    plus Gaussian noise of ``depth_noise_std`` m (the trial's, drawn from ``seed`` and the
    tick), published normalised by ``depth_range`` (near, far) m as ``fingertip_depth`` =
    (z - near) / (far - near). When the marker is hidden, its place is carried with
    ``hand_position`` (the HandTracker's, read when this output is asked, so of the same frame)
    at the offset it was last seen at, and its depth with the depth around the carried point at
    the difference last seen. ``fingertip_valid`` is 1 once the marker has been seen (seen or
    carried since), ``fingertip_seen`` 1 when this tick saw it.

    .. pydrake_system::

        name: FingertipTracker
        input_ports:
        - color_image
        - depth_image
        - hand_position
        - hand_valid
        output_ports:
        - fingertip_position
        - fingertip_valid
        - fingertip_seen
        - fingertip_depth

    ``fingertip_position`` depends on ``hand_position`` directly (a carried marker moves with
    the hand's centre), which is the HandTracker's state: no algebraic loop.
    """

    def __init__(
        self,
        width: int,
        height: int,
        period: float = 1.0 / 15.0,
        config: MarkerConfig | None = None,
        offset: float = 0.0,
        depth_range: tuple[float, float] = (0.2, 0.6),
        depth_noise_std: float = 0.0,
        seed: int = 0,
    ):
        super().__init__()
        _check_ticks(period, offset)
        self._config = config or MarkerConfig()
        self._config.validate()
        near, far = (float(d) for d in depth_range)
        if not (np.isfinite(near) and np.isfinite(far) and 0 <= near < far):
            raise ConfigError(f"depth_range: expected 0 <= near < far (m), got {tuple(depth_range)!r}")
        if not (np.isfinite(depth_noise_std) and depth_noise_std >= 0):
            raise ConfigError(f"depth_noise_std: expected >= 0 m, got {depth_noise_std!r}")
        self._near, self._span = near, far - near
        self._noise, self._seed, self._period = float(depth_noise_std), int(seed), float(period)
        self._size = np.array([width, height], float)
        self._image = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        self._depth = self.DeclareAbstractInputPort("depth_image", AbstractValue.Make(ImageDepth32F(width, height)))
        self._hand = self.DeclareVectorInputPort("hand_position", 2)
        self._hand_valid = self.DeclareVectorInputPort("hand_valid", 1)
        self._marker = self.DeclareAbstractState(AbstractValue.Make(MarkerState(point=self._size / 2.0)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, float(offset), self._update)
        ticket = {self.abstract_state_ticket(self._marker)}
        self.DeclareVectorOutputPort(
            "fingertip_position",
            2,
            self._calc_position,
            prerequisites_of_calc={self.abstract_state_ticket(self._marker), self._hand.ticket()},
        )
        self.DeclareVectorOutputPort("fingertip_valid", 1, self._calc_valid, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("fingertip_seen", 1, self._calc_seen, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("fingertip_depth", 1, self._calc_depth, prerequisites_of_calc=ticket)

    def _state(self, context) -> MarkerState:
        return context.get_abstract_state(self._marker).get_value()

    def _frame(self, port, context, channels: int) -> np.ndarray | None:
        if not port.HasValue(context):
            return None
        frame = getattr(port.Eval(context), "data", None)
        if frame is None or frame.shape[:2] != (int(self._size[1]), int(self._size[0])) or frame.shape[2] != channels:
            return None
        return frame

    def _update(self, context, state) -> EventStatus:
        frame = self._frame(self._image, context, 4)
        depth = self._frame(self._depth, context, 1)
        hand_px = self._hand.Eval(context) * self._size
        new = step_marker(
            self._state(context), frame, hand_px, self._hand_valid.Eval(context)[0] > 0.5, self._config, depth
        )
        if self._noise > 0 and np.isfinite(new.depth):  # the trial's depth noise (a stereo match's error)
            noise = tick_rng(self._seed, context.get_time(), self._period).standard_normal() * self._noise
            new = dataclasses.replace(new, depth=new.depth + noise)
        state.get_mutable_abstract_state(self._marker).set_value(new)
        return EventStatus.Succeeded()

    def _calc_position(self, context, output) -> None:
        point = carried_point(self._state(context), self._hand.Eval(context) * self._size)
        output.SetFromVector(normalise(point, *self._size))

    def _calc_valid(self, context, output) -> None:
        output.SetAtIndex(0, float(self._state(context).valid))

    def _calc_seen(self, context, output) -> None:
        output.SetAtIndex(0, float(self._state(context).seen))

    def _calc_depth(self, context, output) -> None:
        output.SetAtIndex(0, (self._state(context).depth - self._near) / self._span)


class PixelNoise(LeafSystem):
    """The eye's sensor noise: ``color_image`` with Gaussian noise of ``std`` grey
    levels on each colour channel of each pixel, new at each frame (a window of a table
    drawn once from ``seed``, at an offset drawn from the frame's tick on a ``period`` grid,
    :class:`~drake_mmimit.perception.noise.PixelNoiseTable`: a run repeats bit for bit),
    clipped to [0, 255].

    .. pydrake_system::

        name: PixelNoise
        input_ports:
        - color_image
        output_ports:
        - color_image

    The output is computed when a tracker's tick evaluates it (cached for the other
    tracker at the same instant): nothing renders unless a tracker asks.
    """

    def __init__(self, width: int, height: int, std: float, seed: int, period: float = 1.0 / 15.0):
        super().__init__()
        if not (np.isfinite(std) and std >= 0):
            raise ConfigError(f"std: expected >= 0 grey levels, got {std!r}")
        if not period > 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self._std, self._seed, self._period = float(std), int(seed), float(period)
        self._shape = (int(height), int(width))
        self._noise = PixelNoiseTable((*self._shape, 3), self._std, self._seed)  # drawn once
        self._image = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(width, height)),
            self._calc,
            prerequisites_of_calc={self.time_ticket(), self._image.ticket()},
        )

    def _calc(self, context, output) -> None:
        image = self._image.Eval(context)
        out = output.get_mutable_value()
        if image.data.shape[:2] != self._shape:
            out.resize(image.width(), image.height())
            out.mutable_data[:] = image.data
            return
        rng = tick_rng(self._seed, context.get_time(), self._period)
        self._noise.apply(image.data, rng, out.mutable_data)
