"""The paper's imitation on the iCub station (issue #8): one N = 50 exploration and the
default demonstration, shared by the tests of this module (they run on one worker)."""

import json

import numpy as np
import pytest

from drake_mmimit import icub_constants as K
from drake_mmimit.cli import main
from drake_mmimit.errors import DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.wiring import LIMIT_OVERSHOOT_DEG
from drake_mmimit.pipelines.demonstrate import run_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.pipelines.imitation_files import write_imitation
from drake_mmimit.scenario import Scenario
from drake_mmimit.settings import Variant

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def explored():
    return run_exploration(Scenario(), 50, progress=False)


@pytest.fixture(scope="module")
def demonstration():
    return run_demonstration(Scenario(), progress=False).demonstration


@pytest.fixture(scope="module")
def files(explored, demonstration, tmp_path_factory):
    folder = tmp_path_factory.mktemp("imitation_inputs")
    return explored.dataset.save(folder / "dataset.npz"), demonstration.save(folder / "demonstration.npz")


def test_explore_50_touches_keys_and_never_leaves_the_joint_limits(explored):
    """Moved here from test_explore.py, to share its exploration with the imitation tests."""
    assert np.count_nonzero(explored.dataset.blocks["touch"]) >= 5
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    q = explored.joint_positions
    tol = np.deg2rad(LIMIT_OVERSHOOT_DEG)  # the servo's overshoot past a clamped command
    assert np.all(q >= lim[:, 0] - tol) and np.all(q <= lim[:, 1] + tol)
    assert explored.summary()["within_joint_limits"]


def test_imitation_holds_the_shoulder_yaw_within_5_degrees_and_writes_every_output(explored, demonstration, tmp_path):
    result = imitate(explored.dataset, demonstration, Scenario(), progress=False)
    deviation = result.constrained_deviation_deg
    assert result.constrained_joints == ["shoulder_yaw"] and deviation[0] < 5.0, deviation
    summary = write_imitation(result, tmp_path)
    for name in ("result.json", "fig5_imitation.png", "eye.mp4", "piano.html"):
        assert (tmp_path / name).stat().st_size > 1000, name
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["notes_demonstrated"] == ["F4", "G4"] and saved["notes_played"] == summary["notes_played"]
    assert len(saved["series"]["times"]) == len(result.times) == summary["control_ticks"] > 100
    # The replay shows the hand's executed path and the reference on the key plane.
    assert result.replay.meshcat.HasPath("/imitation/executed_hand_path")
    assert result.replay.meshcat.HasPath("/imitation/reference_on_key_plane")
    assert "set_animation" in (tmp_path / "piano.html").read_text()


def test_a_braked_shoulder_yaw_stays_within_5_degrees_too(explored, demonstration):
    scenario = Scenario()
    scenario.imitation.lock_constrained_joints = True
    result = imitate(explored.dataset, demonstration, scenario, progress=False, record=False)
    assert result.constrained_deviation_deg[0] < 5.0


def test_cli_piano_with_saved_files_prints_the_notes_and_writes_the_results(files, tmp_path, capsys):
    dataset, demonstration = files
    out = tmp_path / "piano"
    assert main(["piano", "--dataset", str(dataset), "--demonstration", str(demonstration), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "notes demonstrated: F4 G4" in printed and "notes played:" in printed and "clean success" in printed
    # Issue #14, must-show 2: the strict verdict is printed first, with each window's notes;
    # the paper's lenient success (seed 0 plays F4 then G4 in order, issue #8) beside it.
    lines = printed.splitlines()
    verdict = next(i for i, line in enumerate(lines) if line.startswith(("NOTE-ACCURATE (", "NOT note-accurate (")))
    lenient = next(i for i, line in enumerate(lines) if "the paper's success" in line)
    assert verdict < lenient and "F4 at 7." in lines[verdict] and "G4 at 18." in lines[verdict]
    assert "(demonstrated notes in order, others allowed) " in lines[lenient]
    assert lines[verdict + 1].startswith("who pressed what:") and " N" in lines[verdict + 1]
    result = json.loads((out / "result.json").read_text())
    assert result["strict"]["windows"][0]["key"] == "F4" and "sounded" in result["strict"]["windows"][0]
    strict = result["strict"]
    assert result["note_accurate"] == (all(w["right"] for w in strict["windows"]) and not strict["stray_notes"])
    assert result["verdict"] == lines[verdict]
    assert all(n["presser"] and n["peak_force_n"] > 0 for n in result["press_forces"]["notes"])
    assert result["files"]["piano_roll"].endswith("piano_roll.png") and (out / "piano_roll.png").stat().st_size
    assert (out / "result.json").is_file() and (out / "eye.mp4").is_file()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--radius", "0"], "expected a number > 0"),
        (["--radius", "nan"], "expected a number > 0"),
    ],
)
def test_cli_piano_refuses_a_bad_radius_with_one_line(files, tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit):
        main(["piano", *argv, "--out", str(tmp_path)])
    assert message in capsys.readouterr().err


def test_cli_imitate_refuses_a_truncated_or_mismatched_file_with_one_line_before_simulating(files, tmp_path, capsys):
    dataset, demonstration = files
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(dataset.read_bytes()[:300])
    argv = ["imitate", "--dataset", str(truncated), "--demonstration", str(demonstration), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert str(truncated) in err and len(err.splitlines()) == 1
    # A dataset and a demonstration swapped: each file is refused as what it is not.
    argv = ["imitate", "--dataset", str(demonstration), "--demonstration", str(dataset), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_a_dataset_without_vision_is_refused_naming_the_field(explored, demonstration):
    d = explored.dataset
    no_vision = SensorimotorDataset(
        blocks={"proprioception": d.blocks["proprioception"], "touch": d.blocks["touch"]},
        A=d.A,
        joint_names=d.joint_names,
        joint_lower=d.joint_lower,
        joint_upper=d.joint_upper,
        duration=d.duration,
    )
    with pytest.raises(DatasetError, match="modalities"):
        imitate(no_vision, demonstration, Scenario(), progress=False, record=False)


def test_with_the_skin_dead_the_one_note_task_is_played_and_inferred_touch_agrees_where_the_press_moves(
    explored, tmp_path
):
    """Section III-C: one note, held in constant contact, the fingertip skin dead; the
    controller takes the touch inferred from the senses left in place of the missing sense.
    The percentages of ticks with a touch error are reported beside the paper's (14.8%, 4%).
    The default infers touch's state from the fingertip's image point and depth (#31: the keys'
    plane over the babbled states), within the paper's 4%, and plays the note deaf too (the
    press made on the inferred touch alone). The paper's variant, the change inferred from the
    arm's and integrated, agrees with the reference on 84% of the ticks of #14's row press,
    knn20_fingertip, whose arm moves as babbling did (seed 0, the 10 ms step; 89% with #15's
    4 ms step)."""
    # The imitation without trial noise (the babbling has it); the experiment (`drake-mmimit
    # experiment inference`) reports it with noise over 10 seeds.
    scenario = Scenario().noiseless()
    scenario.demonstration.keys = ["F4"]
    scenario.demonstration.hold_s = 12.0
    scenario.demonstration.points = 105
    one_note = run_demonstration(scenario, progress=False).demonstration
    assert one_note.notes == ["F4"]
    scenario.imitation.dead_skin = True
    scenario.imitation.infer_touch = True
    result = imitate(explored.dataset, one_note, scenario, progress=False, record=False)
    percent = result.touch_error_percent()
    summary = write_imitation(result, tmp_path)
    print(f"III-C touch error, default: {percent} (paper 14.8%, 4%)")
    assert result.note_accurate, result.score.verdict()  # it played F4, with the skin dead
    assert percent["executed"] < 14.8 and summary["touch_error_percent"] == percent
    assert result.true_touch is not None and result.inferred_touch is not None
    assert percent["inferred"] <= 4.0, percent
    scenario.imitation.deaf = True
    deaf = imitate(explored.dataset, one_note, scenario, progress=False, record=False)
    print(f"III-C touch error, deaf: {deaf.touch_error_percent()}")
    assert deaf.note_accurate and deaf.press_forces["peak_press_force_n"] <= 3.0, deaf.score.verdict()
    scenario.imitation.deaf = False
    scenario.imitation.inference_method = "change"  # the paper's variant
    Variant("knn20_fingertip").apply(scenario.imitation)
    rowed = imitate(explored.dataset, one_note, scenario, progress=False, record=False).touch_error_percent()
    print(f"III-C touch error, knn20_fingertip: {rowed}")
    assert rowed["inferred_agrees_with_reference"] >= 80.0, rowed


def test_the_baseline_aimed_at_the_sensed_fingertip_plays_the_two_notes_note_accurately_and_gently(demonstration):
    """Issue #14, must-show 3 (one of its pairs; benchmarks/imitation_variants.py plays pairs across the octave): DiffIK
    aims the pad with the fingertip's marker as the eye sees it, on the teacher's and on the
    robot's hand, and presses 8.5 mm (past the sounding point, short of the stop)."""
    scenario = Scenario()
    scenario.imitation.controller = "diffik"
    scenario.imitation.modalities = ["proprioception", "fingertip", "touch"]
    result = imitate(None, demonstration, scenario, progress=False, record=False)
    score = result.score
    assert result.visual == "fingertip" and "fingertip" in result.errors()
    assert score.note_accurate, score.verdict()
    forces = result.press_forces
    assert [n["presser"] for n in forces["notes"]] == ["icub::middle_tip_collision"] * 2
    assert forces["peak_press_force_n"] <= 2.0 and forces["largest_other_force_n"] < 0.5, forces


def test_the_fingertip_variant_imitates_the_marker_from_what_babbling_learned(explored, demonstration):
    """The learned controller of #14-#17 with the fingertip's marker in place of the hand's
    centre: the dataset has the marker's block, the controller follows the teacher's marker."""
    assert explored.dataset.blocks["fingertip"].shape == (2, 50)
    scenario = Scenario()
    Variant("knn20_fingertip").apply(scenario.imitation)
    result = imitate(explored.dataset, demonstration, scenario, progress=False, record=False)
    assert result.visual == "fingertip" and result.void_searches == 0
    assert 0.0 < result.summary()["fingertip_seen_percent"] <= 100.0  # how often the marker was seen
    assert np.median(result.vision_error_px()) < 10.0, np.median(result.vision_error_px())
