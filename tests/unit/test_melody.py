"""Melodies (#17): what the teacher can be asked to play, and one line for what it cannot."""

import pytest

from drake_mmimit.errors import ConfigError, ScenarioError
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.melody import MELODIES, MelodyNote, melody_text, parse_melody
from drake_mmimit.scenario import Scenario, ValidateScenario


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
