"""The piano keyboard's key state turned into notes (paper section III: the robot must
play the demonstrated notes; success is judged by the notes played, section III-A)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError


class NoteEvent(NamedTuple):
    """One note-on (on=True) or note-off event, at simulated time ``time`` (s)."""

    time: float
    note: str
    on: bool


class KeyboardMonitor(LeafSystem):
    """Key travel -> notes sounding and a log of note events.

    A key sounds once it is down more than ``sound_fraction`` of its dip and stops once it
    is back above ``release_fraction`` (a little hysteresis, so one press is one note, as
    a digital piano's two-contact keys do). Sampled every ``period`` s; the log holds the
    first ``capacity`` events (``dropped_events`` counts the rest).

    .. pydrake_system::

        name: KeyboardMonitor
        input_ports:
        - keyboard_state
        output_ports:
        - key_travel
        - notes_sounding
        - note_events

    ``keyboard_state`` is the keys' [positions (m, 0 at rest, -dip at the stop),
    velocities]; ``key_travel`` is the dip in metres (>= 0); ``notes_sounding`` 0/1 per
    key; ``note_events`` a list of :class:`NoteEvent`.
    """

    def __init__(
        self,
        note_names: Sequence[str],
        dip: float,
        sound_fraction: float = 0.7,
        release_fraction: float = 0.6,
        period: float = 0.002,
        capacity: int = 1024,
    ):
        super().__init__()
        if not 0.0 < release_fraction <= sound_fraction < 1.0:
            raise ConfigError(
                f"release_fraction: expected 0 < release_fraction <= sound_fraction < 1, "
                f"got {release_fraction!r} and {sound_fraction!r}"
            )
        if dip <= 0:
            raise ConfigError(f"dip: expected > 0 m, got {dip!r}")
        if period <= 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self.note_names = tuple(note_names)
        n = len(self.note_names)
        self._n = n
        self._on = sound_fraction * dip
        self._off = release_fraction * dip
        self._capacity = int(capacity)
        self._was = np.zeros(n, dtype=bool)
        self._now = np.zeros(n, dtype=bool)
        self._input = self.DeclareVectorInputPort("keyboard_state", 2 * n)
        # [travel (n), sounding (n)]; log: [count, dropped, (time, key, on) x capacity].
        self._keys = self.DeclareDiscreteState(2 * n)
        self._log = self.DeclareDiscreteState(2 + 3 * self._capacity)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "key_travel", n, self._calc_travel, prerequisites_of_calc={self.discrete_state_ticket(self._keys)}
        )
        self.DeclareVectorOutputPort(
            "notes_sounding", n, self._calc_sounding, prerequisites_of_calc={self.discrete_state_ticket(self._keys)}
        )
        self.DeclareAbstractOutputPort(
            "note_events",
            lambda: AbstractValue.Make([]),
            self._calc_events,
            prerequisites_of_calc={self.discrete_state_ticket(self._log)},
        )

    def _update(self, context, discrete_state) -> None:
        n = self._n
        x = self._input.Eval(context)
        keys = discrete_state.get_mutable_vector(self._keys).get_mutable_value()
        travel = keys[:n]
        np.negative(x[:n], out=travel)
        np.maximum(travel, 0.0, out=travel)
        was = self._was
        np.greater(keys[n:], 0.5, out=was)
        now = self._now
        np.copyto(now, np.where(was, travel > self._off, travel > self._on))
        keys[n:] = now
        changed = np.flatnonzero(now != was)
        if changed.size:
            log = discrete_state.get_mutable_vector(self._log)
            data = log.get_mutable_value()
            t = context.get_time()
            for k in changed:
                count = int(data[0])
                if count < self._capacity:
                    data[2 + 3 * count : 5 + 3 * count] = (t, k, float(now[k]))
                    data[0] = count + 1
                else:
                    data[1] += 1

    def _calc_travel(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._keys).value()[: self._n])

    def _calc_sounding(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._keys).value()[self._n :])

    def _calc_events(self, context, output) -> None:
        output.set_value(self.note_events(context))

    def note_events(self, context) -> list[NoteEvent]:
        """The logged note events, in time order."""
        data = context.get_discrete_state(self._log).value()
        count = int(data[0])
        rows = data[2 : 2 + 3 * count].reshape(count, 3)
        return [NoteEvent(float(t), self.note_names[int(k)], bool(on > 0.5)) for t, k, on in rows]

    def dropped_events(self, context) -> int:
        return int(context.get_discrete_state(self._log).value()[1])


def notes_played(events: Sequence[NoteEvent]) -> list[str]:
    """The notes in the order they started (note-on events)."""
    return [e.note for e in events if e.on]


class KeyPressForces(LeafSystem):
    """Who presses each key, and how hard: every ``period`` s, the largest normal contact
    force (N) on each keyboard body and the geometry that exerts it, from the plant's
    contact results (point contact). Beside them, the largest force on any keyboard body
    from a geometry other than the ``playing`` one (the non-playing fingers, the palm).

    ``bodies`` maps a plant BodyIndex (as int) to its row (the keys in note order, then the
    keybed); ``pressers`` maps each GeometryId that may touch the keyboard to its index in
    ``presser_names``. The state, published by ``press_forces``, is
    [force, presser] per row, then [force, presser] from any non-playing geometry; a presser
    is -1 where nothing touches.

    .. pydrake_system::

        name: KeyPressForces
        input_ports:
        - contact_results
        output_ports:
        - press_forces
    """

    def __init__(
        self,
        bodies: dict[int, int],
        pressers: dict,
        presser_names: Sequence[str],
        playing: int | None,
        period: float = 0.01,
    ):
        super().__init__()
        if period <= 0:
            raise ConfigError(f"period: expected > 0 s, got {period!r}")
        self.presser_names = tuple(presser_names)
        self.rows = max(bodies.values()) + 1 if bodies else 0
        self._bodies = dict(bodies)
        self._pressers = dict(pressers)
        self._playing = -2 if playing is None else int(playing)
        self._input = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._state = self.DeclareDiscreteState(np.tile([0.0, -1.0], self.rows + 1))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("press_forces", self._state)

    def _update(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        x[0::2] = 0.0
        x[1::2] = -1.0
        results = self._input.Eval(context)
        other = 2 * self.rows
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            pair = info.point_pair()
            if a in self._bodies:
                row, presser = self._bodies[a], self._pressers.get(pair.id_B, -1)
            elif b in self._bodies:
                row, presser = self._bodies[b], self._pressers.get(pair.id_A, -1)
            else:
                continue
            force = abs(float(np.dot(info.contact_force(), pair.nhat_BA_W)))
            if force > x[2 * row]:
                x[2 * row], x[2 * row + 1] = force, presser
            if presser != self._playing and force > x[other]:
                x[other], x[other + 1] = force, presser


def press_attribution(
    times: np.ndarray,
    forces: np.ndarray,
    presser_names: Sequence[str],
    note_names: Sequence[str],
    spans: Sequence,
    playing: str | None = None,
    lead_s: float = 0.05,
) -> dict:
    """Who pressed each note and how hard, from a log of :class:`KeyPressForces`' output
    (``times`` (T,), ``forces`` (T, 2 rows + 2)) and the notes played (``spans``: objects
    with ``key``, ``on``, ``off`` on the log's clock). Each note gets the geometry that
    pushed its key hardest from ``lead_s`` before its onset until it stopped, and that peak
    normal force (N). The run gets its peak press force (over the notes) and the largest
    force on the keyboard from anything but the ``playing`` geometry, with its name."""
    times = np.asarray(times, float)
    forces = np.asarray(forces, float)
    notes = []
    for span in spans:
        k = list(note_names).index(span.key)
        inside = (times >= span.on - lead_s) & (times <= span.off + 1e-9)
        if not inside.any():
            notes.append({"key": span.key, "on_s": round(span.on, 3), "presser": None, "peak_force_n": 0.0})
            continue
        idx = np.flatnonzero(inside)
        best = idx[int(np.argmax(forces[idx, 2 * k]))]
        presser = int(forces[best, 2 * k + 1])
        notes.append(
            {
                "key": span.key,
                "on_s": round(span.on, 3),
                "presser": presser_names[presser] if presser >= 0 else None,
                "peak_force_n": round(float(forces[best, 2 * k]), 3),
            }
        )
    other = forces.shape[1] - 2
    k_other = int(np.argmax(forces[:, other])) if len(forces) else 0
    worst = int(forces[k_other, other + 1]) if len(forces) else -1
    return {
        "notes": notes,
        "playing_geometry": playing,
        "peak_press_force_n": max((n["peak_force_n"] for n in notes), default=0.0),
        "largest_other_force_n": round(float(forces[k_other, other]), 3) if len(forces) else 0.0,
        "largest_other_presser": presser_names[worst] if worst >= 0 else None,
        "largest_other_time_s": round(float(times[k_other]), 3) if len(forces) else None,
    }
