"""Exploration on the iCub station (issue #4, items 2, 3 and 5) and its CLI."""

import json

import numpy as np
import pytest

from drake_mmimit import icub_constants as K
from drake_mmimit.cli import main
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.geometry import X_WEye, intrinsics
from drake_mmimit.kinematics import project
from drake_mmimit.pipelines.explore import explore, run_exploration, sample_primitives
from drake_mmimit.scenario import DumpScenario, LoadScenario, Scenario
from drake_mmimit.station import MakeStation

pytestmark = pytest.mark.slow


def _projected_palm(scenario, q_rows):
    plant = MakeStation(scenario).GetSubsystemByName("plant")
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("icub")
    hand = plant.GetBodyByName("hand", arm)
    out = []
    for q in q_rows:
        plant.SetPositions(context, arm, q)
        out.append(
            project(X_WEye(scenario), plant.EvalBodyPoseInWorld(context, hand).translation(), *intrinsics(scenario))
        )
    return np.array(out)


def test_explore_20_builds_S_and_A_of_the_papers_shapes_with_vision_signs_right():
    scenario = Scenario()
    run = run_exploration(scenario, 20, progress=False)
    d = run.dataset
    assert d.blocks["proprioception"].shape == (7, 20)
    assert d.blocks["vision"].shape == (2, 20)
    assert d.blocks["touch"].shape == (1, 20)
    assert d.A.shape == (7, 20)
    assert np.array_equal(d.A, sample_primitives(scenario, 20).A)  # every column is the commanded v_i
    assert d.valid.all()
    # Where each stroke started: the return starts where its primitive's first half ended,
    # and (in one segment) the next primitive where the return ended.
    for m in d.modalities:
        assert np.allclose(d.start_blocks[m] + d.blocks[m], d.return_start_blocks[m], rtol=0, atol=1e-12), m
        ends = d.return_start_blocks[m] + d.return_blocks[m]
        first_of_segment = np.arange(20) % scenario.exploration.segment_primitives == 0
        assert np.allclose(ends[:, :-1][:, ~first_of_segment[1:]], d.start_blocks[m][:, 1:][:, ~first_of_segment[1:]])
    # Vision columns agree in sign with the palm's projected motion over each first half: from
    # where the stroke started to where it ended (the proprioception the dataset recorded there).
    span = d.joint_upper - d.joint_lower
    q0 = (d.joint_lower[:, None] + d.start_blocks["proprioception"] * span[:, None]).T
    q1 = q0 + (d.blocks["proprioception"] * span[:, None]).T
    palm = _projected_palm(scenario, np.vstack([q0, q1]))
    moved = palm[20:] - palm[:20]  # px
    S_V = d.blocks["vision"].T * [scenario.eye.camera.width, scenario.eye.camera.height]
    checked = 0
    for i in range(20):
        if np.linalg.norm(moved[i]) <= 5.0:
            continue
        for axis in (0, 1):
            if abs(moved[i, axis]) > 5.0:
                assert np.sign(S_V[i, axis]) == np.sign(moved[i, axis]), (i, axis, S_V[i], moved[i])
                checked += 1
    assert checked >= 10


def test_same_seed_gives_a_bit_identical_dataset_and_another_seed_another():
    a = explore(Scenario(random_seed=11), 3, progress=False)
    b = explore(Scenario(random_seed=11), 3, progress=False)
    c = explore(Scenario(random_seed=12), 3, progress=False)
    assert a.equals(b)
    assert not np.array_equal(a.A, c.A) and not np.array_equal(a.S(), c.S())


def test_explore_rejects_a_modality_the_station_does_not_have():
    with pytest.raises(ValueError, match="modalities: unknown"):
        explore(Scenario(), 2, modalities=("proprioception", "smell"), progress=False)


def test_cli_explore_writes_the_dataset_and_figures(tmp_path, capsys):
    assert main(["explore", "--primitives", "2", "--duration", "1.0", "--seed", "3", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "babbled 2 primitives" in printed and "dataset.npz" in printed
    for name in ("dataset.npz", "fig2_exploration.png", "fig4_visual_trajectories.png", "exploration.json"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "exploration.json").read_text())
    assert summary["n_primitives"] == 2 and summary["seed"] == 3 and summary["duration"] == 1.0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--primitives", "0"], "expected a whole number >= 1"),
        (["--primitives", "2", "--duration", "0"], "expected a number > 0"),
    ],
)
def test_cli_explore_rejects_bad_arguments_with_one_line(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit):
        main(["explore", *argv, "--out", str(tmp_path)])
    assert message in capsys.readouterr().err


def test_cli_explore_rejects_vmin_above_vmax(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("exploration: {vmin_deg_s: [20, 0, 0, 0, 0, 0, 0]}\n")
    assert main(["explore", "--primitives", "2", "--out", str(tmp_path), "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "exploration.vmin_deg_s[0]" in err and len(err.splitlines()) == 1


def test_a_saved_datasets_provenance_rebuilds_the_scenario_that_made_it(tmp_path):
    scenario = Scenario(random_seed=5)
    scenario.eye.camera.width, scenario.eye.camera.height = 240, 180
    scenario.noise.taxel_blink_probability = 0.02
    scenario.senses.tracker.flow.max_features = 60
    scenario.plant_config.time_step = 0.001
    scenario.exploration.duration = 0.4
    dataset = explore(scenario, 1, progress=False)
    loaded = SensorimotorDataset.load(dataset.save(tmp_path / "dataset.npz"))
    rebuilt = LoadScenario(data=loaded.provenance[0]["scenario_yaml"])
    assert DumpScenario(rebuilt) == DumpScenario(scenario)
    assert (rebuilt.eye.camera.width, rebuilt.eye.camera.height) == (240, 180)
    assert rebuilt.noise.taxel_blink_probability == 0.02 and rebuilt.plant_config.time_step == 0.001
    # The normalisation is data a machine can compare: the vision block's image size.
    assert loaded.normalisation["vision"]["width"] == 240 and loaded.normalisation["vision"]["height"] == 180
    np.testing.assert_allclose(loaded.normalisation["proprioception"]["lower"], np.deg2rad(K.ARM_LIMITS_DEG[:, 0]))


def _segment_scenario(segment: int) -> Scenario:
    """Short primitives (d = 0.5 s), no trial noise, babbling in segments of ``segment``."""
    scenario = Scenario().noiseless()
    scenario.exploration.duration = 0.5
    scenario.exploration.segment_primitives = segment
    return scenario


def test_babbling_in_segments_keeps_the_first_segment_and_only_the_return_drift_of_the_rest():
    """#15: primitive i is in segment i // segment_primitives, each segment from the arm's
    start. The first segment is the one-run babbling bit for bit; a later segment's first
    primitive starts at the start posture where the one run starts it wherever the last
    return stroke left the arm: its columns differ by that drift only (measured: 0.0008 of
    a joint's range in proprioception at most; bounded here by 0.01); A is the same draw."""
    whole = run_exploration(_segment_scenario(0), 4, progress=False)
    parts = run_exploration(_segment_scenario(2), 4, progress=False)
    assert np.array_equal(parts.dataset.A, whole.dataset.A)
    for name in whole.dataset.modalities:
        assert np.array_equal(parts.dataset.blocks[name][:, :2], whole.dataset.blocks[name][:, :2]), name
    drift = np.abs(parts.dataset.blocks["proprioception"][:, 2:] - whole.dataset.blocks["proprioception"][:, 2:])
    print(f"segment drift: proprioception {drift.max():.4f} of a joint's range")
    assert drift.max() < 0.01
    # The return strokes bring the arm back near where it started: the drift a segment drops.
    q = whole.joint_positions
    start = q[0]
    assert np.rad2deg(np.abs(q[-1] - start)).max() < 3.0
    segments = parts.dataset.provenance[0]["segments"]
    assert [(g["first"], g["n"]) for g in segments] == [(0, 2), (2, 2)]
    assert segments[0]["noise_seed"] == 0 and segments[1]["noise_seed"] != 0  # its own trial noise


def test_segments_side_by_side_on_a_pool_give_the_serial_numbers_bit_for_bit():
    from drake_mmimit.experiments.sweep import MakeExecutor

    scenario = _segment_scenario(2)
    scenario.noise.pixel_std = 2.0  # with noise: each segment draws its own, the same either way
    serial = run_exploration(scenario, 4, progress=False).dataset
    with MakeExecutor(workers=2) as pool:
        pooled = run_exploration(scenario, 4, progress=False, executor=pool).dataset
    assert pooled.equals(serial)
