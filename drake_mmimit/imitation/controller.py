"""RangeSearchImitationController: the paper's multimodal imitation (section II-B) as a
LeafSystem around the pure core :class:`~drake_mmimit.imitation.search.RangeSearchImitation`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation import press
from drake_mmimit.imitation.search import ActiveRows, RangeSearchImitation
from drake_mmimit.settings import LearningSettings, SearchSettings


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
    tick where touch is sensed and its reference is 1 commands zero (holds the key). With
    neighbours near the posture, the search is over the columns babbled nearest the sensed
    posture (every joint of the ``proprioception`` input).

    With ``press.mode`` "phase" the press is a phase of its own
    (:mod:`drake_mmimit.imitation.press`: follow, descend, hold, lift): touch is not a row of
    the search; the phase is made from ``touch_reference``, the sensed ``touch`` and
    ``hearing`` (the notes the robot hears sounding, one per key), along the press direction
    learned from the dataset, and kept in the Context (``press_phase``). ``deaf``: the press
    is made on touch alone (its ``hearing`` input is then connected to silence).

    .. pydrake_system::

        name: RangeSearchImitationController
        input_ports:
        - <modality> (the sensed value, one per active modality, in order)
        - <modality>_reference (its reference on the active rows)
        - <modality>_valid (for the modalities in ``validity``)
        - hearing (with press.mode "phase")
        output_ports:
        - velocity
        - command_timestamp
        - num_neighbours
        - void_searches
        - skipped_ticks
        - learned_columns
        - learning_ticks
        - press_phase

    With ``learning`` (:class:`~drake_mmimit.settings.LearningSettings`, enabled) it learns
    while playing (paper III-B): stuck or void, it babbles small probes around the posture
    (velocities within ``velocity_range`` (rad/s, J each) times the settings' scale, the
    ``held`` joints at 0, drawn from ``seed`` and the probe's number) and searches their
    columns beside the dataset's from then on. The columns live in the Context (discrete
    state); ``learned_columns`` counts them and ``learning_ticks`` the control ticks spent
    probing.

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
        learning: LearningSettings | None = None,
        velocity_range: tuple[Sequence[float], Sequence[float]] | None = None,
        held: Sequence[int] = (),
        seed: int = 0,
        hearing_size: int = 1,
        deaf: bool = False,
    ):
        super().__init__()
        if not (np.isfinite(period) and period > 0):
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        if not (np.isfinite(send_period) and 0 < send_period <= period):
            raise ConfigError(f"send_period: expected in (0, period = {period}] s, got {send_period!r}")
        if not start >= 0:
            raise ConfigError(f"start: expected >= 0 s, got {start!r}")
        settings = settings or SearchSettings()
        settings.validate()
        if settings.solve.solver == "servo":
            raise ConfigError("solve.solver: 'servo' is the LearnedServoController's (imitation/servo_controller.py)")
        self._phased = settings.press.mode == "phase"
        self._deaf = bool(deaf)  # the press made on touch alone (press.next_phase)
        # With the press a phase of its own, touch is no row of the search: it (with its
        # reference and what the robot hears) makes the phase.
        searched = {m: r for m, r in rows.items() if not (self._phased and m == "touch")}
        self.core = RangeSearchImitation(dataset, ActiveRows(searched), settings, scale=(dataset.duration / 2) / period)
        unknown = [v for v in validity if v not in self.core.rows]
        if unknown:
            raise ConfigError(f"validity: {unknown} are not active modalities {list(self.core.rows)}")
        self._period = float(period)
        self._J = self.core.J
        self._declare_senses(dataset, validity)
        self._declare_press(dataset, rows, hearing_size)
        self._declare_state()
        self._learning = None
        if learning is not None and learning.enabled:
            self._declare_learning(dataset, learning, velocity_range, held, seed)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, start, self.update)
        self.DeclarePeriodicDiscreteUpdateEvent(send_period, start, self._send)
        self._declare_outputs()

    def _declare_senses(self, dataset: SensorimotorDataset, validity: Sequence[str]) -> None:
        """The sensed and reference inputs of the searched modalities (their rows in order)."""
        self._sensed, self._references = [], []
        for name, idx in self.core.rows.items():
            size = dataset.blocks[name].shape[0]
            rows_ = slice(None) if list(idx) == list(range(size)) else np.array(idx)  # a slice copies nothing
            self._sensed.append((self.DeclareVectorInputPort(name, size), rows_, len(idx)))
            self._references.append(self.DeclareVectorInputPort(f"{name}_reference", len(idx)))
        self._valid = [self.DeclareVectorInputPort(f"{v}_valid", 1) for v in validity]
        self._e = np.zeros(self.core.M)
        self._wanted = np.zeros(self.core.M)
        names = list(self.core.rows)
        self._proprioception = self._sensed[names.index("proprioception")][0] if "proprioception" in names else None
        if self.core.by_posture and self._proprioception is None:
            raise ConfigError("neighbours.near 'posture': expected proprioception among the active modalities")
        self._posture = self.core.settings.solve.posture_gain > 0
        if self._posture and ("proprioception" not in names or dataset.blocks["proprioception"].shape[0] != self._J):
            raise ConfigError("posture_gain: expected proprioception of every joint among the active modalities")

    def _declare_press(self, dataset: SensorimotorDataset, rows: Mapping, hearing_size: int) -> None:
        """Touch's part: holding a key in contact, or the press as a phase of its own (its
        inputs, its direction learned from babbling and its state)."""
        names = list(self.core.rows)
        self._hold = self.core.settings.press.hold_in_contact
        if self._hold and "touch" not in names:
            raise ConfigError("hold_in_contact: expected touch among the active modalities")
        self._touch = (
            (self._sensed[names.index("touch")][0], self._references[names.index("touch")]) if self._hold else None
        )
        if not self._phased:
            return
        if "touch" not in rows:
            raise ConfigError("press.mode 'phase': expected touch among the modalities (its reference makes the press)")
        if int(hearing_size) != hearing_size or hearing_size < 1:
            raise ConfigError(f"hearing_size: expected a whole number >= 1 (one per key), got {hearing_size!r}")
        self._touch = (self.DeclareVectorInputPort("touch", 1), self.DeclareVectorInputPort("touch_reference", 1))
        self._hearing = self.DeclareVectorInputPort("hearing", int(hearing_size))
        self._geometry = press.press_geometry(self.core.rows, dataset.normalisation)
        self.press_direction = press.learn_press_direction(
            dataset, self.core.rows, self._geometry, self.core.settings.neighbours.include_return
        )
        # The press's own memory: the references of the last ticks (oldest first), the
        # direction of the press under way with its units per mm, and whether it has begun.
        M = self.core.M
        self._lookback = L = max(2, int(round(self.core.settings.press.lookback_s / self._period)) + 1)
        self._memory_at = {"history": slice(0, L * M), "direction": slice(L * M, L * M + M), "per_mm": L * M + M}
        self._memory_at["begun"] = L * M + M + 1
        self._memory = self.DeclareDiscreteState(L * M + M + 2)  # one group, laid out by _memory_at
        self._r = np.zeros(M)

    def _declare_state(self) -> None:
        """The controller's state, in named groups: the command (J) and its stamp; the
        counts (neighbours, void searches, skipped ticks); the start posture (J) and whether it
        is kept; the press phase."""
        J = self._J
        self._command = self.DeclareDiscreteState(J)
        self._stamp = self.DeclareDiscreteState(1)
        self._counts = self.DeclareDiscreteState(3)
        self._start_posture = self.DeclareDiscreteState(J)
        self._posture_kept = self.DeclareDiscreteState(1)
        self._phase = self.DeclareDiscreteState(1)

    def _declare_learning(self, dataset, learning: LearningSettings, velocity_range, held, seed) -> None:
        learning.validate("learning.")
        if velocity_range is None:
            raise ConfigError("velocity_range: expected (vmin, vmax) in rad/s for learning while playing")
        if self.core.by_posture:
            raise ConfigError("learning.enabled: learning while playing searches by the wanted change, not the posture")
        names = list(self.core.rows)
        touch = self._references[names.index("touch")] if "touch" in names else None
        self._learning = _Learner(
            self.core, learning, velocity_range, held, seed, dataset.duration, self._period, touch
        )
        self._learned = self.DeclareDiscreteState(self._learning.size)

    def _declare_outputs(self) -> None:
        self.DeclareStateOutputPort("velocity", self._command)
        self.DeclareStateOutputPort("command_timestamp", self._stamp)
        counts = {self.discrete_state_ticket(self._counts)}
        for name, i in (("num_neighbours", 0), ("void_searches", 1), ("skipped_ticks", 2)):
            self.DeclareVectorOutputPort(name, 1, self._count(i), prerequisites_of_calc=counts)
        learned = {self.discrete_state_ticket(self._learned)} if self._learning is not None else {self.nothing_ticket()}
        for name in ("learned_columns", "learning_ticks"):
            self.DeclareVectorOutputPort(name, 1, self._learning_output(name), prerequisites_of_calc=learned)
        self.DeclareStateOutputPort("press_phase", self._phase)

    @property
    def period(self) -> float:
        return self._period

    def _learning_output(self, name: str):
        def calc(context, output):
            if self._learning is None:
                output.SetAtIndex(0, 0.0)
                return
            output.SetAtIndex(0, self._learning.counter(context.get_discrete_state(self._learned).value(), name))

        return calc

    def _count(self, i: int):
        def calc(context, output):
            output.SetAtIndex(0, context.get_discrete_state(self._counts).GetAtIndex(i))

        return calc

    def _sensed_rows(self, context) -> np.ndarray:
        """The sensed values on the active rows (what a probe's stroke moves)."""
        out, k = self._learning.sensed, 0
        for sensed, rows, n in self._sensed:
            out[k : k + n] = sensed.Eval(context)[rows]
            k += n
        return out

    def wanted_displacement(self, context) -> np.ndarray:
        """e = reference - state on the active rows, at ``context`` (the references, in order,
        kept in ``_r`` with the press a phase)."""
        k = 0
        for (sensed, rows, n), reference in zip(self._sensed, self._references, strict=True):
            if self._phased:
                r = self._r[k : k + n]
                r[:] = reference.Eval(context)
                np.subtract(r, sensed.Eval(context)[rows], out=self._e[k : k + n])
            else:
                np.subtract(reference.Eval(context), sensed.Eval(context)[rows], out=self._e[k : k + n])
            k += n
        return self._e

    def update(self, context, discrete_state) -> None:
        """One control tick (the periodic update it declares)."""
        command = discrete_state.get_mutable_vector(self._command).get_mutable_value()
        counts = discrete_state.get_mutable_vector(self._counts).get_mutable_value()
        for port in self._valid:
            if not port.Eval(context)[0] > 0.5:
                self._lost(discrete_state, command, counts)
                return
        if self._hold:
            sensed, reference = self._touch
            if sensed.Eval(context)[0] > 0.5 and reference.Eval(context)[0] > 0.5:
                command[:] = 0.0  # the key is down where it should be: hold it
                return
        s = self._proprioception.Eval(context) if self._posture or self.core.by_posture else None
        posture_error = None
        if self._posture:
            start = discrete_state.get_mutable_vector(self._start_posture).get_mutable_value()
            kept = discrete_state.get_mutable_vector(self._posture_kept).get_mutable_value()
            if kept[0] < 0.5:
                start[:] = s
                kept[0] = 1.0
            posture_error = start - s
        e = self.wanted_displacement(context)
        if self._phased:
            e = self._press(context, discrete_state, e)
            if e is None:  # hold still
                command[:] = 0.0
                return
        if self._learning is not None:
            learned = discrete_state.get_mutable_vector(self._learned).get_mutable_value()
            probe = self._learning.probe_command(context, learned, self._sensed_rows(context))
            if probe is not None:  # probing: the probe's stroke, not the search's command
                command[:] = probe
                return
            result = self.core.command(e, posture_error, extra=self._learning.columns(learned))
            self._learning.after_search(context, learned, e, result.void, self._sensed_rows(context))
        else:
            result = self.core.command(e, posture_error, posture=s if self.core.by_posture else None)
        command[:] = result.command
        counts[0] = result.neighbours
        if result.void:
            counts[1] += 1.0

    def _lost(self, discrete_state, command, counts) -> None:
        """A tick whose sense is lost: no command, counted as skipped."""
        if self._learning is not None:  # a probe whose sense is lost stops unrecorded
            self._learning.stop(discrete_state.get_mutable_vector(self._learned).get_mutable_value())
        command[:] = 0.0
        counts[0] = 0.0
        counts[2] += 1.0

    def _press(self, context, discrete_state, e: np.ndarray) -> np.ndarray | None:
        """The press phase's next phase (kept in the state's phase) and the displacement it
        wants (None: hold still). The references are ``_r`` (read by
        :meth:`wanted_displacement`)."""
        M, L, at = self.core.M, self._lookback, self._memory_at
        memory = discrete_state.get_mutable_vector(self._memory).get_mutable_value()
        history, vector = memory[at["history"]].reshape(L, M), memory[at["direction"]]
        if memory[at["begun"]] < 0.5:  # the first tick: a history of this reference, babbling's direction
            history[:] = self._r
            vector[:] = self.press_direction.vector
            memory[at["per_mm"]] = self.press_direction.per_mm
            memory[at["begun"]] = 1.0
        else:
            history[:-1] = history[1:]
            history[-1] = self._r
        settings = self.core.settings.press
        direction = press.PressDirection(vector, float(memory[at["per_mm"]]), 0, 0)
        sensed, reference = self._touch
        heard = self._hearing.Eval(context).max() > 0.5
        touching = sensed.Eval(context)[0] > 0.5
        geometry = self._geometry
        split = press.split_displacement(e, direction.vector, geometry, self._wanted)
        phase_state = discrete_state.get_mutable_vector(self._phase).get_mutable_value()
        before = int(phase_state[0])
        phase = press.next_phase(
            before,
            touch_reference=reference.Eval(context)[0] > 0.5,
            touching=touching,
            heard=heard,
            lateral_px=split[1],
            overshoot_mm=-split[0] / direction.per_mm,
            settings=settings,
            deaf=self._deaf,
        )
        if phase == press.DESCEND and before == press.FOLLOW and settings.direction == "teacher":
            # A press begins: the way the teacher came down onto its key.
            direction = press.teacher_direction(history, geometry, self.press_direction)
            vector[:] = direction.vector
            memory[at["per_mm"]] = direction.per_mm
            split = None  # along the new direction
        phase_state[0] = phase
        moves = press.wanted_displacement(
            phase,
            e,
            touching=touching or heard,  # a key heard is under the fingertip, whatever touch says yet
            direction=direction,
            geometry=geometry,
            settings=settings,
            period=self._period,
            out=self._wanted,
            split=split,
        )
        return self._wanted if moves else None

    def _send(self, context, discrete_state) -> None:
        discrete_state.get_mutable_vector(self._stamp).SetAtIndex(0, context.get_time())


class _Learner:
    """The bookkeeping of learning while playing, over one discrete-state vector (layout in
    ``__init__``); the probe's velocity is drawn from (seed, probe number), so a run repeats."""

    def __init__(self, core, settings: LearningSettings, velocity_range, held, seed, duration, period, touch_reference):
        self.core, self.settings = core, settings
        self.vmin, self.vmax = (np.asarray(v, float) * settings.scale for v in velocity_range)
        self.held = list(held)
        self.seed = int(seed)
        self.touch = touch_reference
        M, J, L = core.M, core.J, settings.max_columns
        # The stall and the probe's half-stroke in control ticks of this controller's period.
        self.stall_ticks = settings.ticks(settings.stall_s, period)
        self.half_stroke_ticks = settings.ticks(settings.half_stroke_s, period)
        # A column learned from a stroke of h control ticks at velocity v moved the rows as
        # babbling's primitive of velocity v * (h T) / (d / 2) would in its half-stroke d/2.
        self.to_primitive = self.half_stroke_ticks * period / (duration / 2)
        self.returns = core.settings.neighbours.include_return
        names = ["mode", "tick", "probes_left", "probe", "best", "stall", "columns", "ticks"]
        self.at = {n: i for i, n in enumerate(names)}
        k = len(names)
        self.v = slice(k, k + J)
        self.s0 = slice(k + J, k + J + M)
        self.SW = slice(k + J + M, k + J + M + M * L)
        self.A = slice(self.SW.stop, self.SW.stop + J * L)
        self.size = self.A.stop
        self.M, self.J, self.L = M, J, L
        self.sensed = np.zeros(M)  # scratch for the controller's reading of the active rows

    def stop(self, x) -> None:
        x[self.at["mode"]], x[self.at["stall"]] = 0, 0

    def counter(self, x, name: str) -> float:
        return float(x[self.at["columns"]] if name == "learned_columns" else x[self.at["ticks"]])

    def columns(self, x) -> tuple[np.ndarray, np.ndarray]:
        n = int(x[self.at["columns"]])
        return x[self.SW].reshape(self.M, self.L)[:, :n], x[self.A].reshape(self.J, self.L)[:, :n]

    def _key_wanted(self, context) -> bool:
        return self.touch is not None and self.touch.Eval(context)[0] > 0.5

    def _new_velocity(self, x) -> None:
        rng = np.random.default_rng([self.seed, int(x[self.at["probe"]])])
        x[self.at["probe"]] += 1
        v = rng.uniform(self.vmin, self.vmax)
        v[self.held] = 0.0
        x[self.v] = v

    def after_search(self, context, x, e, void: bool, sensed: np.ndarray) -> None:
        """After a search tick: is the imitation stuck (void, or no progress)? Then start."""
        at, s = self.at, self.settings
        error = float(np.linalg.norm(self.core.weights * e))
        if x[at["stall"]] == 0 or error < (1 - s.stall_fraction) * x[at["best"]]:
            x[at["best"]] = error
            x[at["stall"]] = 1
        else:
            x[at["stall"]] += 1
        stuck = void or x[at["stall"]] > self.stall_ticks
        room = x[at["columns"]] + (2 if self.returns else 1) <= self.L
        if stuck and room and not self._key_wanted(context):
            x[at["mode"]], x[at["tick"]], x[at["probes_left"]] = 1, 0, s.probes
            self._new_velocity(x)
            x[self.s0] = sensed  # where the stroke starts (its column: where it ends - this)

    def _append(self, x, dS: np.ndarray, v: np.ndarray) -> None:
        n = int(x[self.at["columns"]])
        if n >= self.L:
            return
        x[self.SW].reshape(self.M, self.L)[:, n] = self.core.weights * dS
        x[self.A].reshape(self.J, self.L)[:, n] = v * self.to_primitive
        x[self.at["columns"]] = n + 1

    def probe_command(self, context, x, sensed: np.ndarray) -> np.ndarray | None:
        """While probing, the stroke's velocity (and the columns of finished strokes)."""
        at, h = self.at, self.half_stroke_ticks
        if x[at["mode"]] < 0.5:
            return None
        if self._key_wanted(context):  # a key should be held: stop, record the stroke nothing
            self.stop(x)
            return None
        x[at["ticks"]] += 1
        tick = int(x[at["tick"]])
        v = x[self.v]
        if tick == h:  # the forward stroke ends
            self._append(x, sensed - x[self.s0], v)
            x[self.s0] = sensed
        elif tick == 2 * h:
            if self.returns:
                self._append(x, sensed - x[self.s0], -v)
            x[at["probes_left"]] -= 1
            if x[at["probes_left"]] <= 0 or x[at["columns"]] + (2 if self.returns else 1) > self.L:
                self.stop(x)
                return None
            x[at["tick"]] = 0
            self._new_velocity(x)
            x[self.s0] = sensed
            tick = 0
        x[at["tick"]] = tick + 1
        return (v if tick < h else -v).copy()
