"""The imitation experiment (paper sections II-B, II-C and III-A): the robot plays back the
teacher's demonstration by range search over what it learned, with one joint held, and (optionally)
with its skin dead and touch inferred.

``imitate(dataset, demonstration, scenario)`` builds the station and the senses
(:func:`~drake_mmimit.pipelines.harness.StartRig`), the imitation
(:func:`~drake_mmimit.pipelines.piano_imitation.AddPianoImitation`: the references, the
:class:`~drake_mmimit.imitation.controller.RangeSearchImitationController` or the model-based
baseline, the keyboard's note log), runs the demonstration's length and reads the run back
(:func:`~drake_mmimit.pipelines.imitation_logs.ReadImitationResult`: an
:class:`~drake_mmimit.pipelines.imitation_result.ImitationResult`);
:func:`~drake_mmimit.pipelines.imitation_files.write_imitation` writes it out."""

import numpy as np
from pydrake.geometry import Rgba

from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.geometry import X_WEye, X_WKeyboard, intrinsics
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.kinematics import palm_pose
from drake_mmimit.layout import hand_centre
from drake_mmimit.pipelines.harness import BuildRun, LookAtKeyboard, StartRig
from drake_mmimit.pipelines.imitation_logs import ReadImitationResult
from drake_mmimit.pipelines.imitation_result import ImitationResult
from drake_mmimit.pipelines.piano_imitation import AddPianoImitation, check_imitation_inputs, imitation_scenario
from drake_mmimit.scenario import Scenario
from drake_mmimit.viz import OfflineMeshcat


def imitate(
    dataset: SensorimotorDataset | None,
    demonstration: Demonstration,
    scenario: Scenario,
    *,
    progress: bool = True,
    meshcat=None,
    record: bool = True,
) -> ImitationResult:
    """Plays the demonstration back on the iCub station by range search over ``dataset`` (paper
    II-B), as ``scenario.imitation`` says; with ``record``, keeps the eye's frames and a Meshcat
    replay for :func:`~drake_mmimit.pipelines.imitation_files.write_imitation`. With
    ``imitation.controller`` = "diffik" the model-based baseline plays instead (``dataset`` unused,
    may be None). The wiring is :func:`~drake_mmimit.pipelines.piano_imitation.AddPianoImitation`'s,
    the reading :func:`~drake_mmimit.pipelines.imitation_logs.ReadImitationResult`'s."""
    scenario = imitation_scenario(scenario, demonstration)
    check_imitation_inputs(dataset, demonstration, scenario)
    if record and meshcat is None:
        meshcat = OfflineMeshcat()
    if meshcat is not None:
        LookAtKeyboard(meshcat, scenario)
    rig = StartRig(scenario, meshcat=meshcat)
    piano = AddPianoImitation(
        builder=rig.builder,
        station=rig.station,
        senses=rig.senses,
        scenario=scenario,
        dataset=dataset,
        demonstration=demonstration,
        record_frames=record,
    )
    run = BuildRun(rig, scenario, record=record)
    run.advance(piano.end_time, step=piano.settings.period, desc="imitation", unit="tick", progress=progress)
    result = ReadImitationResult(piano, run.context, wall_seconds=run.wall_seconds)
    if meshcat is not None and record:
        _draw_paths(meshcat, scenario, result, result.reference_values)
        result.replay = run
    return result


def back_project_to_plane(scenario: Scenario, pixels: np.ndarray, z: float) -> np.ndarray:
    """World points (K, 3) where the eye's rays through ``pixels`` (K, 2) meet the plane z."""
    fx, fy, cx, cy = intrinsics(scenario)
    X = X_WEye(scenario)
    rays_C = np.c_[(pixels[:, 0] - cx) / fx, (pixels[:, 1] - cy) / fy, np.ones(len(pixels))]
    rays_W = rays_C @ X[:3, :3].T
    origin = X[:3, 3]
    s = (z - origin[2]) / rays_W[:, 2]
    return origin + s[:, None] * rays_W


def _draw_paths(meshcat, scenario: Scenario, result: ImitationResult, values) -> None:
    """The hand's executed path (its centre, from the joint angles) and the visual
    reference back-projected onto the key plane, as Meshcat lines in the replay."""
    centre = np.r_[hand_centre(), 1.0]
    executed = np.array([(palm_pose(q) @ centre)[:3] for q in result.joint_positions])
    z = float(X_WKeyboard(scenario).translation()[2])
    reference = back_project_to_plane(scenario, values.T * np.asarray(result.image_size, float), z)
    meshcat.SetLine("/imitation/executed_hand_path", executed.T, 3.0, Rgba(0.1, 0.4, 1.0, 1.0))
    meshcat.SetLine("/imitation/reference_on_key_plane", reference.T, 3.0, Rgba(1.0, 0.6, 0.0, 1.0))
