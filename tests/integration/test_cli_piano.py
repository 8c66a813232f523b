"""``drake-mmimit piano`` with the model-based baseline, and the record of how a run was made
(issue #21, must-show 4 and 5)."""

import dataclasses
import json

import pytest

from drake_mmimit.cli import main
from drake_mmimit.scenario import DumpScenario, LoadScenario, Scenario

pytestmark = pytest.mark.slow

#: The default piece (F4 then G4), played faster so the test stays short.
SHORT_PIECE = "demonstration: {keys: [F4, G4], lead_in_s: 0.5, move_s: 2.5, press_s: 1.0, hold_s: 1.5, points: 0}\n"


def test_piano_with_the_baseline_plays_the_default_piece_note_accurately_and_says_how_it_was_made(tmp_path, capsys):
    scenario_file = tmp_path / "short.yaml"
    scenario_file.write_text(SHORT_PIECE)
    out = tmp_path / "piano"
    assert (
        main(["piano", "--controller", "diffik", "--seed", "4", "--scenario", str(scenario_file), "--out", str(out)])
        == 0
    )
    printed = capsys.readouterr().out
    assert printed.splitlines()[3].startswith("NOTE-ACCURATE"), printed  # the verdict leads, after the 3 phases
    assert not (out / "exploration").exists()  # the baseline needs no babbling
    result = json.loads((out / "result.json").read_text())
    assert result["note_accurate"] and result["notes_played"] == ["F4", "G4"]
    assert result["press_forces"]["peak_press_force_n"] < 3.0
    run = result["run"]
    assert run["controller"] == "diffik" and run["random_seed"] == 4 and run["package_version"]
    rebuilt = LoadScenario(data=run["scenario_yaml"])
    expected = LoadScenario(filename=scenario_file)
    expected.random_seed = 4
    expected.imitation.controller = "diffik"
    assert DumpScenario(rebuilt) == DumpScenario(expected)
    assert run["trial_noise"] == dataclasses.asdict(rebuilt.noise) == dataclasses.asdict(Scenario().noise)


def test_imitate_without_a_dataset_is_refused_for_the_range_search_in_one_line(tmp_path, capsys):
    assert main(["imitate", "--demonstration", str(tmp_path / "d.npz"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--dataset" in err and "--controller diffik" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()
