"""The exploration experiment on the iCub station (paper section II-A): babble, record S
and A, draw Fig. 2 and Fig. 4. The wiring itself is robot-agnostic
(:func:`drake_mmimit.exploration.wiring.AddExploration`); this is its iCub use.

``run_exploration`` is built from public pieces a Drake user composes in a diagram of their
own: :func:`babbling_segment` (segment k's scenario, with its start posture, its eye's rate
and its seed, and its primitives), :func:`AddPianoExploration` (the iCub senses' ports into
AddExploration) and :func:`ReadExplorationRun` (the dataset and the logs from a context).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from tqdm import tqdm

from drake_mmimit import icub_constants as K
from drake_mmimit.bounds import MAX_PRIMITIVES, check_at_most
from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.wiring import AddExploration, Exploration, ExplorationRun
from drake_mmimit.geometry import X_WEye, X_WKeyboard, intrinsics
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic
from drake_mmimit.kinematics import palm_pose, project
from drake_mmimit.layout import NOTE_NAMES, fingertip_marker_point, key_top_point
from drake_mmimit.naming import check_in_builder, check_prefix
from drake_mmimit.pipelines.figures import figure_2, figure_4
from drake_mmimit.pipelines.harness import BuildRun, StartRig
from drake_mmimit.plumbing import ARM_INSTANCE
from drake_mmimit.scenario import DumpScenario, LoadScenario, Scenario, babbling_tracker_offset, babbling_tracker_period
from drake_mmimit.scripted import pad_point_in_hand
from drake_mmimit.seeding import derive_seed, rng_for
from drake_mmimit.senses import ICUB_MODALITIES, ModalityNormalisation, Senses


def sample_primitives(scenario: Scenario, n_primitives: int) -> ActuationPrimitives:
    """The scenario's primitives: magnitudes from its seed, in rad/s (the ranges were
    checked when the scenario was loaded or built)."""
    ex = scenario.exploration
    return ActuationPrimitives.sample(
        n_primitives,
        np.deg2rad(ex.vmin_deg_s),
        np.deg2rad(ex.vmax_deg_s),
        ex.duration,
        rng_for(scenario.random_seed, "babbling.primitives"),
        start=ex.start,
    )


def run_exploration(
    scenario: Scenario,
    n_primitives: int,
    modalities: Sequence[str] = tuple(ICUB_MODALITIES),
    progress: bool = True,
    meshcat=None,
    executor: Executor | None = None,
) -> ExplorationRun:
    """Babbles N primitives on the iCub station and records S and A (section II-A).

    The babbling runs in segments of ``exploration.segment_primitives`` primitives
    (:func:`babbling_segments`), each from the arm's start; with ``executor`` the segments
    run side by side on it (the same numbers, bit for bit, as one after the other)."""
    _check_modalities(modalities)
    check_at_most("n_primitives", n_primitives, MAX_PRIMITIVES, "primitives", "about an hour of babbling here")
    primitives = sample_primitives(scenario, n_primitives)
    segments = babbling_segments(scenario, n_primitives)
    if len(segments) == 1:
        return _babble(segment_scenario(scenario, 0), primitives, modalities, progress, meshcat)
    started = time.perf_counter()
    parts = [(segment_scenario(scenario, k), _slice(primitives, first, n)) for k, first, n in segments]
    if executor is None or meshcat is not None:
        runs = [_babble(sc, prims, modalities, progress, meshcat) for sc, prims in parts]
    else:
        futures = [
            executor.submit(
                babble_segment,
                scenario_yaml=DumpScenario(sc),
                magnitudes=prims.magnitudes.tolist(),
                modalities=list(modalities),
            )
            for sc, prims in parts
        ]
        runs = [f.result() for f in tqdm(futures, desc="babbling segments", unit="segment", disable=not progress)]
    return join_babbling_segments(scenario, n_primitives, runs, wall_seconds=time.perf_counter() - started)


def join_babbling_segments(
    scenario: Scenario, n_primitives: int, runs: Sequence[ExplorationRun], *, wall_seconds: float = 0.0
) -> ExplorationRun:
    """One babbling of ``n_primitives`` from the runs of its segments, in order (segment k's
    from :func:`babbling_segment` (scenario, n_primitives, k), read by
    :func:`ReadExplorationRun`): their columns in order, their logs on one clock, and the
    provenance ``run_exploration`` records (each segment's first primitive, count and seed)."""
    segments = babbling_segments(scenario, n_primitives)
    if len(runs) != len(segments):
        raise ConfigError(
            f"runs: expected one per segment of the babbling of {n_primitives}, {len(segments)}, got {len(runs)}"
        )
    provenance = _provenance(scenario, n_primitives)
    provenance["segments"] = [
        {"first": first, "n": n, "noise_seed": segment_scenario(scenario, k).random_seed} for k, first, n in segments
    ]
    return ExplorationRun.concatenate(
        runs, sample_primitives(scenario, n_primitives), provenance=provenance, wall_seconds=wall_seconds
    )


def _check_modalities(modalities) -> None:
    unknown = [m for m in modalities if m not in ICUB_MODALITIES]
    if unknown:
        raise ConfigError(f"modalities: unknown {unknown}, the station senses {list(ICUB_MODALITIES)}")
    if not modalities:
        raise ConfigError("modalities: expected at least one modality")


@dataclass
class BabblingSegment:
    """One segment of a babbling, as :func:`babbling_segment` gives it: the ``scenario`` to
    build its station and senses from, its ``primitives`` and the ``provenance`` its dataset
    records (:func:`ReadExplorationRun`)."""

    scenario: Scenario
    primitives: ActuationPrimitives
    provenance: dict


def babbling_segment(scenario: Scenario, n_primitives: int, k: int = 0) -> BabblingSegment:
    """Segment ``k`` of a babbling of ``n_primitives`` (paper II-A, in segments as
    ``run_exploration`` babbles): the scenario to build its station and senses from (its
    posture, :func:`segment_scenario`; its eye's rate, :func:`babbling_scenario`; its seed), its
    primitives (the scenario's draw, :func:`sample_primitives`, on a clock of their own) and its
    provenance. Segment 0 of a babbling of at most ``exploration.segment_primitives`` (10)
    primitives is the whole babbling, bit for bit what ``explore`` records."""
    segments = babbling_segments(scenario, n_primitives)
    if not 0 <= k < len(segments):
        raise ConfigError(f"k: expected a segment in [0, {len(segments)}) of the babbling of {n_primitives}, got {k}")
    _, first, n = segments[k]
    primitives = sample_primitives(scenario, n_primitives)
    if len(segments) > 1:
        primitives = _slice(primitives, first, n)
    segment = segment_scenario(scenario, k)
    return BabblingSegment(babbling_scenario(segment), primitives, _provenance(segment, primitives.N))


def babbling_scenario(scenario: Scenario) -> Scenario:
    """The scenario babbling runs: with ``exploration.tracker_period`` the trackers at that
    period, each tick :data:`~drake_mmimit.scenario.TRACKER_LEAD_S` before a sample."""
    period = babbling_tracker_period(scenario.exploration)
    if not period:
        return scenario
    changed = copy.deepcopy(scenario)
    changed.senses.tracker.period = period
    changed.senses.tracker.offset = babbling_tracker_offset(scenario.exploration)
    return changed


def babbling_segments(scenario: Scenario, n_primitives: int) -> list[tuple[int, int, int]]:
    """(segment k, first primitive, count) of each segment of a babbling of ``n_primitives``.

    Primitive i is in segment i // ``exploration.segment_primitives`` (0: one segment),
    whatever N is, so that babbling N' > N records the same first N columns as babbling N
    (:meth:`SensorimotorDataset.first`). Each segment starts from the arm's start posture,
    where in one long run primitive i starts where primitive i - 1's return stroke left it:
    a primitive returns to where it started only up to the servo's following error and the
    contacts it made (measured by ``tests/integration/test_explore.py``); that drift is what
    a segment's first primitive does not inherit."""
    size = scenario.exploration.segment_primitives or n_primitives
    return [(k, first, min(size, n_primitives - first)) for k, first in enumerate(range(0, n_primitives, size))]


def segment_scenario(scenario: Scenario, k: int) -> Scenario:
    """Segment ``k``'s scenario: segment 0 is the scenario itself (at the first of
    ``exploration.segment_offsets_deg``, home by default); a later segment starts at its
    offset from home (k modulo their number) and draws its own trial noise (sensors and start
    jitter) from a seed of its own, derived from the scenario's (its primitives are the
    scenario's, :func:`sample_primitives`)."""
    offsets = scenario.exploration.segment_offsets_deg
    offset = np.asarray(offsets[k % len(offsets)], float) if offsets else np.zeros(len(scenario.arm.home_deg))
    if k == 0 and not offset.any():
        return scenario
    segment = copy.deepcopy(scenario)
    segment.arm.home_deg = (np.asarray(scenario.arm.home_deg, float) + offset).tolist()
    segment.exploration.segment_offsets_deg = []  # one segment, at its own start
    if k > 0:
        segment.random_seed = derive_seed(scenario.random_seed, f"babbling.segment{k}")
    return segment


def babble_segment(*, scenario_yaml: str, magnitudes: list, modalities: list[str]) -> ExplorationRun:
    """One segment, in a worker: the primitives of ``magnitudes`` (n x J, rad/s) babbled
    on the station of ``scenario_yaml`` (plain data: it crosses process boundaries)."""
    scenario = LoadScenario(data=scenario_yaml)
    ex = scenario.exploration
    primitives = ActuationPrimitives(np.asarray(magnitudes, float), ex.duration, ex.start)
    return _babble(scenario, primitives, modalities, False, None)


def _slice(primitives: ActuationPrimitives, first: int, n: int) -> ActuationPrimitives:
    """Primitives ``first`` .. ``first + n - 1``, on a clock of their own (from ``start``)."""
    return ActuationPrimitives(primitives.magnitudes[first : first + n].copy(), primitives.duration, primitives.start)


def _provenance(scenario: Scenario, n: int) -> dict:
    return {"seed": scenario.random_seed, "n": n, "robot": "icub_left_arm", "scenario_yaml": DumpScenario(scenario)}


def AddPianoExploration(
    *,
    builder: DiagramBuilder,
    station: Diagram,
    senses: Senses,
    scenario: Scenario,
    primitives: ActuationPrimitives,
    modalities: Sequence[str] | None = None,
    prefix: str = "",
) -> Exploration:
    """The babbling ``run_exploration`` runs (paper II-A), added to a diagram of one's own: the
    iCub ``station`` (a MakeStation diagram in ``builder``) and its ``senses``
    (:func:`~drake_mmimit.senses.AddSenses`), both built from ``scenario`` (a segment's, from
    :func:`babbling_segment`); every modality of ``modalities`` (and its validity) recorded and
    logged at the eye's period, the command as the arm applied it (``modalities`` None: every
    modality the senses sense, all of :data:`~drake_mmimit.senses.ICUB_MODALITIES` but
    ``orientation`` when one's own hand tracker has no ``hand_orientation``). Run it past
    ``primitives.end_time + exploration.send_period`` and read it with
    :func:`ReadExplorationRun`. ``prefix`` names every system added."""
    check_prefix(prefix)
    ports = senses.modality_ports()
    if modalities is None:
        modalities = [m for m in ICUB_MODALITIES if m in ports]
    _check_modalities(modalities)
    if "orientation" in modalities and "orientation" not in ports:
        raise ConfigError(
            "modalities: 'orientation' needs the hand tracker's output 'hand_orientation' (1), which "
            f"{type(senses.hand_tracker).__name__} has not (leave it out of modalities)"
        )
    check_in_builder(builder, {"station": station, **senses.systems()})
    validity = {m: p for m, p in senses.validity_ports().items() if m in modalities}
    return AddExploration(
        builder=builder,
        primitives=primitives,
        modality_ports={m: ports[m] for m in modalities},
        velocity_input=station.GetInputPort(f"{ARM_INSTANCE}.velocity"),
        timestamp_input=station.GetInputPort(f"{ARM_INSTANCE}.command_timestamp"),
        validity_ports=validity,
        send_period=scenario.exploration.send_period,
        log_period=scenario.senses.tracker.period,
        applied_command=station.GetOutputPort(f"{ARM_INSTANCE}.velocity_commanded"),
        prefix=prefix,
    )


def ReadExplorationRun(
    exploration: Exploration,
    root_context: Context,
    scenario: Scenario,
    *,
    wall_seconds: float = 0.0,
    final_image: np.ndarray | None = None,
    provenance: dict | None = None,
) -> ExplorationRun:
    """The dataset (S and A, paper Eq. 2-6, normalised as ``scenario`` says) and the logs of a
    run of :func:`AddPianoExploration`, from the diagram's context after it; ``provenance``: what
    the dataset records of how it was made (a :class:`BabblingSegment`'s; default ``scenario``'s
    seed, N and YAML)."""
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    return exploration.run(
        root_context,
        wall_seconds=wall_seconds,
        final_image=final_image,
        joint_names=K.ARM_JOINT_NAMES,
        joint_lower=lim[:, 0],
        joint_upper=lim[:, 1],
        normalisation=ModalityNormalisation(scenario),
        provenance=provenance if provenance is not None else _provenance(scenario, exploration.babbling.primitives.N),
    )


def _babble(scenario: Scenario, primitives: ActuationPrimitives, modalities, progress: bool, meshcat) -> ExplorationRun:
    """One babbling run of ``primitives`` on the scenario's station, from the arm's start."""
    provenance = _provenance(scenario, primitives.N)
    scenario = babbling_scenario(scenario)
    rig = StartRig(scenario, meshcat=meshcat)
    exploration = AddPianoExploration(
        builder=rig.builder,
        station=rig.station,
        senses=rig.senses,
        scenario=scenario,
        primitives=primitives,
        modalities=modalities,
    )
    run = BuildRun(rig, scenario)
    # Past the last sample at t0_N + d, so that its event is processed.
    run.advance(
        primitives.end_time + exploration.send_period,
        step=primitives.duration / 2,
        desc="babbling",
        unit="half-stroke",
        progress=progress,
    )
    return ReadExplorationRun(
        exploration,
        run.context,
        scenario,
        wall_seconds=run.wall_seconds,
        final_image=run.eye_image(),
        provenance=provenance,
    )


def explore(scenario: Scenario, n_primitives: int, **kwargs) -> SensorimotorDataset:
    """The paper's exploration phase on the iCub station: returns S and A as a dataset."""
    return run_exploration(scenario, n_primitives, **kwargs).dataset


def keys_in_image(scenario: Scenario) -> dict[str, np.ndarray]:
    """Where the playing fingertip's marker is in the eye's image (px) when its pad presses
    each key where the teacher does, the hand at its home orientation (the marker sits on the
    fingertip's back, above the pad): for drawing what of the keyboard babbling covered."""
    X, fx_fy_cx_cy = X_WEye(scenario), intrinsics(scenario)
    X_k = X_WKeyboard(scenario).GetAsMatrix4()
    R_home = palm_pose(np.deg2rad(scenario.arm.home_deg))[:3, :3]
    above_pad = R_home @ (fingertip_marker_point() - pad_point_in_hand())
    return {note: project(X, key_top_point(note, X_k) + above_pad, *fx_fy_cx_cy) for note in NOTE_NAMES}


def write_exploration(run: ExplorationRun, out: str | Path, demonstrated_px: np.ndarray | None = None) -> dict:
    """Writes dataset.npz, fig2_exploration.png, fig4_visual_trajectories.png (when the run
    saw vision; with ``demonstrated_px`` (T, 2) drawn in black) and exploration.json into
    ``out``; returns the summary."""
    out = ensure_output_dir(out)
    files = {
        "dataset": str(run.dataset.save(out / "dataset.npz")),
        "figure_2": str(write_bytes_atomic(out / "fig2_exploration.png", figure_2(run))),
    }
    if "vision" in run.signals and run.image_size is not None:
        made = run.dataset.provenance[0] if run.dataset.provenance else {}
        # The keyboard's keys where the iCub's scenario puts them (another robot: none drawn).
        keys = keys_in_image(LoadScenario(data=made["scenario_yaml"])) if "scenario_yaml" in made else None
        files["figure_4"] = str(
            write_bytes_atomic(out / "fig4_visual_trajectories.png", figure_4(run, demonstrated_px, keys))
        )
    files["summary"] = str(out / "exploration.json")
    summary = {**run.summary(), "seed": run.dataset.seed, "files": files}
    write_json_atomic(out / "exploration.json", summary)
    return summary
