"""Melodies (#17): what the teacher can be asked to play, and one line for what it cannot."""

import re

import numpy as np
import pytest

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError, ScenarioError
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.melody import MELODIES, MelodyNote, melody_text, parse_melody
from drake_mmimit.scenario import DemonstrationConfig, Scenario, ValidateScenario
from drake_mmimit.teacher import (
    TEACHER_MAX_SPEED_M_S,
    teacher_pad_path,
    teacher_speeds,
    tempo_schedule,
)


def test_a_melody_has_white_and_black_keys_repeats_holds_and_rests():
    dut = parse_melody("E4 D#4:1.5 D#4 R:2 c5")
    assert dut == [
        MelodyNote("E4"),
        MelodyNote("D#4", 1.5),
        MelodyNote("D#4"),
        MelodyNote(None, 2.0),
        MelodyNote("C5"),
    ]
    assert melody_text(dut) == "E4 D#4:1.5 D#4 R:2 C5"


def test_the_shipped_melodies_parse_and_stay_in_the_octave():
    assert {"mary", "scale", "black"} <= set(MELODIES)
    assert [n.key for n in parse_melody("mary")] == ["E4", "D4", "C4", "D4", "E4", "E4", "E4"]
    assert [n.key for n in parse_melody("scale")] == ["C4", "D4", "E4", "F4", "G4", "A4", "B4", "C5"]
    black = [n.key for n in parse_melody("black") if not n.is_rest]
    assert black and all("#" in k for k in black)
    for text in MELODIES.values():
        assert all(n.is_rest or n.key in NOTE_NAMES for n in parse_melody(text))


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "the melody is empty"),
        ("R R:2", "only rests"),
        ("E4 C6", "note 'C6' is outside the keyboard's octave"),
        ("B3", "note 'B3' is outside the keyboard's octave"),
        ("E4 H4", "'H4' is not a note name"),
        ("E4:0", "'E4:0' has the duration '0': expected seconds > 0"),
        ("E4:slow", "has the duration 'slow'"),
    ],
)
def test_each_class_of_bad_melody_is_one_line_naming_the_note(text, message):
    with pytest.raises(ConfigError, match=message) as e:
        parse_melody(text)
    assert "\n" not in str(e.value) and str(e.value).startswith("melody: ")


def test_a_scenario_with_a_bad_melody_is_refused_at_validation_naming_the_field():
    scenario = Scenario()
    scenario.demonstration.keys = ["E4", "F9"]
    with pytest.raises(ScenarioError, match=r"^demonstration.keys: note 'F9' is outside"):
        ValidateScenario(scenario)


def test_n_target_grows_with_the_melody_at_5hz_and_is_135_for_the_papers_two_notes():
    d = Scenario().demonstration
    d.points = 0
    assert d.record_points() == 135  # the paper's
    d.keys = MELODIES["mary"].split()
    seven = d.record_points()
    assert seven > 135 and d.record_seconds() >= d.path_seconds()
    assert d.path_seconds() == pytest.approx(d.lead_in_s + 7 * (d.move_s + 2 * d.press_s + d.hold_s))
    d.keys = ["E4", "R:2", "E4:1"]
    assert d.path_seconds() == pytest.approx(d.lead_in_s + 2 * (d.move_s + 2 * d.press_s) + d.hold_s + 2 + 1)


# --------------------------------------------------------------- at a tempo (issue #27)
def _at_tempo(keys: str, tempo: float) -> DemonstrationConfig:
    d = Scenario().demonstration
    d.keys, d.tempo_bpm, d.points = keys.split(), tempo, 0
    return d


def test_the_papers_slow_task_keeps_its_path_a_note_every_11_s():
    d = Scenario().demonstration
    times, pads = teacher_pad_path(d, np.zeros(3), np.eye(4))
    assert times.tolist() == [0.0, 1.0, 6.0, 7.5, 10.5, 12.0, 17.0, 18.5, 21.5, 23.0]
    assert pads[2][2] == pytest.approx(K.BLACK_KEY_RISE + d.clearance_m)  # 25 mm above the black keys


@pytest.mark.parametrize("tempo", [60.0, 120.0])
def test_at_a_tempo_the_teacher_presses_each_note_on_its_beat_and_holds_it_for_its_value(tempo):
    d = _at_tempo("E4 D4 C4:2 R D4:0.5 E4:0.5", tempo)
    ValidateScenario(Scenario(demonstration=d))
    beat = 60.0 / tempo
    times, pads = teacher_pad_path(d, np.zeros(3), np.eye(4))
    bottom = np.abs(pads[:, 2] + d.tempo_press_depth_m) < 1e-12
    downs = [t for t, b, was in zip(times[1:], bottom[1:], bottom[:-1], strict=True) if b and not was]
    first = d.lead_in_s + d.move_s + 0.15 * beat * 0.5  # the shortest note is a quaver
    assert downs == pytest.approx(first + beat * np.array([0, 1, 2, 5, 5.5]))  # the rest takes its beat
    ups = [t for t, b, was in zip(times[1:], bottom[1:], bottom[:-1], strict=True) if was and not b]
    press, move = 0.15 * beat * 0.5, 0.35 * beat * 0.5
    held = np.array(ups) - press - np.array(downs)
    assert held == pytest.approx(beat * np.array([1, 1, 2, 0.5, 0.5]) - 2 * press - move)
    lifted = pads[:, 2][pads[:, 2] > 0][1:]  # between notes: a centimetre above the key's top
    assert lifted == pytest.approx(d.tempo_clearance_m)
    speeds = teacher_speeds(d)
    assert 0 < speeds["press"] <= TEACHER_MAX_SPEED_M_S and 0 < speeds["move"] <= TEACHER_MAX_SPEED_M_S
    assert d.path_seconds() == pytest.approx(downs[-1] + 0.5 * beat - press - move)


def test_a_black_key_at_a_tempo_is_approached_a_centimetre_above_its_own_top():
    d = _at_tempo("F#4 G4", 60.0)
    _, pads = teacher_pad_path(d, np.zeros(3), np.eye(4))
    assert pads[2][2] == pytest.approx(K.BLACK_KEY_RISE + d.tempo_clearance_m)


def test_a_varying_teacher_at_a_tempo_plays_each_note_within_its_jitter():
    d = _at_tempo("E4 D4 C4 D4 E4", 60.0)
    d.vary = True
    plan = tempo_schedule(d, np.random.default_rng(3))
    values = np.array([n.value_s for n in plan.notes])
    assert np.all(np.abs(values - 1.0) <= d.timing_jitter) and values.std() > 0
    assert plan.notes[-1].beat_s + plan.notes[-1].value_s <= d.path_seconds() + plan.press_s + plan.move_s


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(tempo_bpm=300.0, keys=["C4:0.25", "C5:0.25"]), "demonstration.tempo_bpm: expected a tempo at which"),
        (dict(tempo_bpm=-1.0), "demonstration.tempo_bpm: expected beats a minute in (0, 300]"),
        (dict(tempo_bpm=float("nan")), "demonstration.tempo_bpm: expected beats a minute"),
        (dict(tempo_bpm=60.0, tempo_press_beats=0.4), "demonstration.tempo_press_beats"),
        (dict(tempo_bpm=1.0, keys=["E4:100"] * 20), "demonstration.keys: expected a piece the teacher plays in"),
        (dict(hold_s=1e9), "demonstration.hold_s: expected seconds in [0, 1800]"),
        (dict(points=10**9), "demonstration.points: expected at most"),
        (dict(rate_hz=1e6), "demonstration.rate_hz: expected in (0, 100] Hz"),
        (dict(tempo_press_depth_m=0.006), "demonstration.tempo_press_depth_m: expected in (0.007, 0.01) m"),
        (dict(tempo_press_depth_m=0.012), "demonstration.tempo_press_depth_m: expected in (0.007, 0.01) m"),
    ],
)
def test_a_piece_too_fast_or_too_long_is_one_line_naming_the_field(change, field):
    d = Scenario().demonstration
    for name, value in change.items():
        setattr(d, name, value)
    with pytest.raises(ScenarioError, match=re.escape(field)) as e:
        ValidateScenario(Scenario(demonstration=d))
    assert len(str(e.value).splitlines()) == 1


def test_the_fastest_tempo_a_too_fast_piece_is_refused_at_is_one_it_plays_at():
    d = _at_tempo("C4:0.25 C5:0.25", 300.0)
    with pytest.raises(ScenarioError, match=r"at most (\d+) beats a minute") as e:
        ValidateScenario(Scenario(demonstration=d))
    d.tempo_bpm = float(re.search(r"at most (\d+) beats a minute", str(e.value)).group(1)) - 1
    ValidateScenario(Scenario(demonstration=d))
