"""The piano keyboard's key state turned into notes (paper section III: the robot must
play the demonstrated notes; success is judged by the notes played, section III-A)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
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
