"""How large a value a user may write (every magnitude bounded where it enters).

A value that parses but would make a run last for hours, or need more memory than the
machine has, is bad input: it is refused in one line naming the field and the bound, where
it enters (the scenario's ``validate``, the melody and MIDI readers, the CLI's option types),
before anything is allocated. The bounds are ours, chosen an order of magnitude above what
any experiment here needs and below what would take hours on a 2-core machine (measured:
babbling ~0.6 s wall a primitive, an imitation ~1 s wall per simulated second).
"""

from __future__ import annotations

import math

from drake_mmimit.errors import ConfigError

#: The longest piece (the teacher's path, lead-in to the last lift) and the longest
#: simulated run of any command (s): 30 minutes, about as long again in wall time here.
MAX_PIECE_S = 1800.0
#: The most notes (and rests) in one piece: a MIDI file of a whole sonata movement fits.
MAX_NOTES = 1000
#: The fastest tempo (beats a minute): a semiquaver at 300 beats a minute lasts 50 ms.
MAX_TEMPO_BPM = 300.0
#: The largest MIDI file read (bytes): 1000 notes take about 8 kB.
MAX_MIDI_BYTES = 4 * 1024 * 1024
#: The most babbling primitives (N): 5000 take about an hour of wall time here.
MAX_PRIMITIVES = 5000
#: The longest primitive (d, s).
MAX_PRIMITIVE_S = 60.0
#: The most repetitions of an experiment (each babbles and imitates anew).
MAX_REPETITIONS = 1000
#: The most worker processes.
MAX_WORKERS = 256
#: The fastest sampling of any recorder or tracker (Hz): the iCub's eyes give 30 frames a
#: second; the keyboard and the servo run at 100 Hz.
MAX_RATE_HZ = 100.0


def check_at_most(where: str, value: float, bound: float, unit: str, why: str = "") -> None:
    """Refuses ``value`` above ``bound`` (or not finite) in one line naming ``where``."""
    if not (math.isfinite(value) and value <= bound):
        reason = f" ({why})" if why else ""
        raise ConfigError(f"{where}: expected at most {bound:g} {unit}{reason}, got {value!r}")
