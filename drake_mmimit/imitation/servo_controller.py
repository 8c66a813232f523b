"""LearnedServoController: the baseline's control law on what the robot learned (paper II-B's
on-the-fly imitation), a thin LeafSystem around the pure :class:`~drake_mmimit.imitation.servo.LearnedServo`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.servo import LearnedServo, ServoState, TeacherPace
from drake_mmimit.imitation.timing import lateral_lead_s
from drake_mmimit.settings import SearchSettings

#: The fingertip's rows the servo moves, in order.
SERVOED = ("fingertip", "fingertip_depth")


def servo_columns(dataset: SensorimotorDataset, include_return: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The babbled columns the servo's local map is fitted from: (starts (J, n), S (3, n), A
    (J, n)): where each valid stroke started (the normalised posture), its change of the
    fingertip's image point and depth, its joint velocities; with ``include_return``, the
    valid return strokes after them."""
    for name in ("proprioception", *SERVOED):
        if name not in dataset.blocks:
            raise DatasetError(f"modalities: the servo needs the dataset's {name!r} (it has {dataset.modalities})")
    if not dataset.has_starts:
        raise DatasetError("start_blocks: the servo's local map needs the strokes' start postures (babble again)")
    valid = [dataset.valid]
    if include_return and dataset.A_return.shape[1]:
        valid.append(dataset.return_valid)
    keep = np.concatenate(valid)
    returns = len(valid) > 1
    starts = dataset.starts(["proprioception"], include_return=returns)[:, keep]
    S = dataset.S(list(SERVOED), include_return=returns)[:, keep]
    A = dataset.actions(include_return=returns)[:, keep]
    return starts, S, A


class LearnedServoController(LeafSystem):
    """Velocity commands that servo the playing fingertip's image point and depth to the
    teacher's through the local map learned from babbling (:mod:`drake_mmimit.imitation.servo`).

    Every ``period`` s from ``start``: the posture's k nearest babbled columns fit the local
    map (refitted when they change), the phase is decided from the touch reference, touch and
    hearing, and the command is the map's damped inverse of the wanted fingertip velocity with
    the start posture pulled in its null space, the ``held`` joints still, the joint limits
    kept. A tick where ``fingertip_valid`` reads 0 commands zero and is counted as skipped.
    The command is re-stamped every ``send_period`` s for the arm's 100 ms timeout. At a tempo
    (``move_s``: the teacher's move between keys) its visual references are read ahead between
    presses by its depth loop's lag (:meth:`lateral_lead_s`), so that its fingertip is over the
    key when the touch reference turns.

    .. pydrake_system::

        name: LearnedServoController
        input_ports:
        - proprioception
        - fingertip
        - fingertip_depth
        - fingertip_reference
        - fingertip_depth_reference
        - fingertip_valid
        - touch
        - touch_reference
        - hearing
        output_ports:
        - velocity
        - command_timestamp
        - num_neighbours
        - void_searches
        - skipped_ticks
        - learned_columns
        - learning_ticks
        - press_phase

    Its state, in named groups: ``command`` (J, rad/s), ``stamp``, ``counts`` (neighbours,
    void searches, skipped ticks) and the servo's own (:class:`~drake_mmimit.imitation.servo.ServoState`).
    Units: the dataset's normalised spaces in, rad/s out.
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        settings: SearchSettings,
        pace: TeacherPace,
        *,
        period: float,
        send_period: float,
        start: float,
        held: Sequence[int],
        hearing_size: int = 1,
        validity: Sequence[str] = ("fingertip",),
        move_s: float | None = None,
    ):
        super().__init__()
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if not (np.isfinite(send_period) and 0 < send_period <= period):
            raise ConfigError(f"send_period: expected in (0, period = {period}] s, got {send_period!r}")
        if not start >= 0:
            raise ConfigError(f"start: expected >= 0 s, got {start!r}")
        settings.validate()
        if move_s is not None and not (np.isfinite(move_s) and move_s > 0):
            raise ConfigError(f"move_s: expected the teacher's move between keys in s (> 0), got {move_s!r}")
        self._move_s = move_s
        starts, S, A = servo_columns(dataset, settings.neighbours.include_return)
        image, depth = dataset.normalisation["fingertip"], dataset.normalisation["fingertip_depth"]
        self.servo = LearnedServo(
            starts,
            S,
            A,
            half_stroke_s=dataset.duration / 2,
            period=period,
            held=held,
            span=dataset.joint_upper - dataset.joint_lower,
            image_size=(float(image["width"]), float(image["height"])),
            depth_mm_per_unit=1000.0 * (float(depth["far"]) - float(depth["near"])),
            pace=pace,
            settings=settings.servo,
            max_joint_speed=np.deg2rad(settings.servo.max_joint_speed_deg_s),
            k=settings.neighbours.k_nearest,
            ridge=settings.solve.ridge,
        )
        J = dataset.J
        self._J, self._period = J, float(period)
        self._q = self.DeclareVectorInputPort("proprioception", J)
        self._s = self.DeclareVectorInputPort("fingertip", 2)
        self._d = self.DeclareVectorInputPort("fingertip_depth", 1)
        self._r = self.DeclareVectorInputPort("fingertip_reference", 2)
        self._rd = self.DeclareVectorInputPort("fingertip_depth_reference", 1)
        self._valid = [self.DeclareVectorInputPort(f"{m}_valid", 1) for m in validity]
        self._touch = self.DeclareVectorInputPort("touch", 1)
        self._touch_reference = self.DeclareVectorInputPort("touch_reference", 1)
        if int(hearing_size) != hearing_size or hearing_size < 1:
            raise ConfigError(f"hearing_size: expected a whole number >= 1 (one per key), got {hearing_size!r}")
        self._hearing = self.DeclareVectorInputPort("hearing", int(hearing_size))
        self._command = self.DeclareDiscreteState(J)
        self._stamp = self.DeclareDiscreteState(1)
        self._counts = self.DeclareDiscreteState(3)  # neighbours, void searches, skipped ticks
        self._groups = {name: self.DeclareDiscreteState(n) for name, n in ServoState.sizes(J).items()}
        self._group_indices = list(self._groups.values())  # in ServoState's order
        self._fingertip = np.zeros(3)
        self._reference = np.zeros(3)
        self.DeclarePeriodicDiscreteUpdateEvent(period, start, self.update)
        self.DeclarePeriodicDiscreteUpdateEvent(send_period, start, self._send)
        self.DeclareStateOutputPort("velocity", self._command)
        self.DeclareStateOutputPort("command_timestamp", self._stamp)
        counts = {self.discrete_state_ticket(self._counts)}
        for name, i in (("num_neighbours", 0), ("void_searches", 1), ("skipped_ticks", 2)):
            self.DeclareVectorOutputPort(name, 1, self._count(i), prerequisites_of_calc=counts)
        for name in ("learned_columns", "learning_ticks"):  # it learns nothing while playing
            self.DeclareVectorOutputPort(name, 1, lambda context, output: output.SetAtIndex(0, 0.0))
        self.DeclareStateOutputPort("press_phase", self._groups["phase"])

    @property
    def period(self) -> float:
        return self._period

    def press_lead_s(self) -> float:
        """How much earlier its touch reference's rises are read (s): its own descent."""
        return self.servo.press_lead_s()

    def lateral_lead_s(self) -> float:
        """How much further ahead its visual references are read between presses (s, the
        lookahead's ``visual_s``): at a tempo its loop's lag (1/gain, 0.1 s at 10/s), at most
        :data:`~drake_mmimit.imitation.timing.LATERAL_LEAD_OF_MOVE` of the teacher's move
        (:func:`~drake_mmimit.imitation.timing.lateral_lead_s`): read at their time, against the
        teacher heard on its beats, its fingertip was still moving across when the touch
        reference turned, and it played 9/25 at 60 beats a minute (15/25 with the lead:
        docs/results.md). None in the slow task, or with ``visual_lead`` "none"."""
        if self._move_s is None or self.servo.settings.visual_lead == "none":
            return 0.0
        return lateral_lead_s(1.0 / self.servo.gain_per_s, self._move_s)

    def _count(self, i: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._counts).GetAtIndex(i))

        return calc

    def update(self, context, discrete_state) -> None:
        """One control tick (the periodic update it declares)."""
        command = discrete_state.get_mutable_vector(self._command).get_mutable_value()
        counts = discrete_state.get_mutable_vector(self._counts).get_mutable_value()
        for port in self._valid:
            if not port.Eval(context)[0] > 0.5:  # the eye lost the fingertip: hold still
                command[:] = 0.0
                counts[0] = 0.0
                counts[2] += 1.0
                return
        s, r = self._fingertip, self._reference
        s[:2] = self._s.Eval(context)
        s[2] = self._d.Eval(context)[0]
        r[:2] = self._r.Eval(context)
        r[2] = self._rd.Eval(context)[0]
        state = ServoState(*(discrete_state.get_mutable_vector(i).get_mutable_value() for i in self._group_indices))
        self.servo.step(
            state,
            self._q.Eval(context),
            s,
            r,
            touch_reference=self._touch_reference.Eval(context)[0] > 0.5,
            touching=self._touch.Eval(context)[0] > 0.5,
            heard=bool((self._hearing.Eval(context) > 0.5).any()),
            out=command,
        )
        counts[0] = self.servo.neighbours

    def _send(self, context, discrete_state) -> None:
        discrete_state.get_mutable_vector(self._stamp).SetAtIndex(0, context.get_time())
