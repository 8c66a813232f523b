"""A recording carries what the teacher played: ``demonstrate`` at a tempo, then ``imitate
--demonstration`` with no scenario, plays the run ``piano`` plays of the same piece, bit for bit,
with the tempo's tuning applied where the controller is wired."""

import numpy as np
import pytest

from drake_mmimit.cli import main
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.wiring import baseline_heights, press_at_tempo
from drake_mmimit.pipelines import imitate as imitate_module
from drake_mmimit.pipelines.piano_imitation import imitation_scenario
from drake_mmimit.scenario import DumpScenario, Scenario, ValidateScenario

pytestmark = pytest.mark.slow

#: Two notes at a fast tempo, so the runs stay short.
PIECE = ["--melody", "C4 G4", "--tempo", "120"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> dict:
    """The piece demonstrated on its own, and a small babbling (3 primitives) to play it from."""
    folder = tmp_path_factory.mktemp("recorded")
    assert main(["demonstrate", *PIECE, "--out", str(folder / "demonstration")]) == 0
    assert main(["explore", "--primitives", "3", "--out", str(folder / "exploration")]) == 0
    return {
        "demonstration": folder / "demonstration" / "demonstration.npz",
        "dataset": folder / "exploration" / "dataset.npz",
    }


@pytest.fixture
def results(monkeypatch) -> list:
    """Every ImitationResult the commands read back, in order."""
    read, kept = imitate_module.ReadImitationResult, []

    def keep(*args, **kwargs):
        kept.append(read(*args, **kwargs))
        return kept[-1]

    monkeypatch.setattr(imitate_module, "ReadImitationResult", keep)
    return kept


def test_the_demonstration_records_the_piece_the_teacher_played_and_the_imitation_is_made_in_it(recorded):
    demonstration = Demonstration.load(recorded["demonstration"])
    teacher = demonstration.teacher
    assert teacher.keys == ["C4", "G4"] and teacher.tempo_bpm == 120.0 and teacher.points == 0
    # The piano's scenario (the piece given on its command line) and the default one: one imitation.
    piano = Scenario()
    piano.demonstration.keys, piano.demonstration.tempo_bpm, piano.demonstration.points = ["C4", "G4"], 120.0, 0
    dut = imitation_scenario(Scenario(), demonstration)
    ValidateScenario(dut)
    assert DumpScenario(dut) == DumpScenario(imitation_scenario(piano, demonstration))
    assert dut.imitation.period == 1.0 / demonstration.rate_hz  # at the piece's rate
    # The tuning at the tempo is the recording's own (the teacher's 1 cm above the keys and 9.5 mm
    # into them, a press of 0.15 beat).
    heights = baseline_heights(demonstration, dut.imitation.period)
    assert heights["max_descent_m_s"] == pytest.approx((0.01 + 0.0095) / (0.15 * 60.0 / 120.0))
    assert press_at_tempo(dut.imitation, demonstration).search.press.descent_mm_s == 200.0  # 247: at its bound


def test_imitating_a_recording_with_no_scenario_plays_the_piano_run_bit_for_bit(recorded, results, tmp_path):
    # The range search over a small babbling: its press at the tempo is AddImitation's tuning.
    dataset = ["--dataset", str(recorded["dataset"])]
    assert main(["piano", *PIECE, *dataset, "--workers", "1", "--out", str(tmp_path / "p")]) == 0
    assert (
        main(["imitate", "--demonstration", str(recorded["demonstration"]), *dataset, "--out", str(tmp_path / "i")])
        == 0
    )
    piano, dut = results
    assert dut.notes_played == piano.notes_played
    assert np.array_equal(dut.joint_positions, piano.joint_positions)
    assert np.array_equal(dut.commands, piano.commands) and dut.commands.size
    assert dut.run["scenario_yaml"] == piano.run["scenario_yaml"]
    played = Demonstration.load(tmp_path / "p" / "demonstration" / "demonstration.npz")
    assert np.array_equal(played.fingertip, Demonstration.load(recorded["demonstration"]).fingertip)


def test_a_recorded_piece_the_scenario_would_refuse_is_refused_in_one_line_before_imitating(recorded):
    import dataclasses

    from drake_mmimit.errors import DatasetError

    demonstration = Demonstration.load(recorded["demonstration"])
    bad = dataclasses.replace(demonstration.teacher, keys=["C4", "H9"])
    with pytest.raises(DatasetError, match=r"^demonstration.teacher \(the piece recorded with it\): .*'H9'") as e:
        imitation_scenario(Scenario(), dataclasses.replace(demonstration, teacher=bad))
    assert len(str(e.value).splitlines()) == 1
