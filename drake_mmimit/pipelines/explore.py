"""The exploration experiment on the iCub station (paper section II-A): babble, record S
and A, draw Fig. 2 and Fig. 4. The wiring itself is robot-agnostic
(:func:`drake_mmimit.exploration.wiring.AddExploration`); this is its iCub use.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.wiring import AddExploration, ExplorationRun
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic
from drake_mmimit.pipelines.figures import figure_2, figure_4
from drake_mmimit.pipelines.harness import BuildRun, StartRig
from drake_mmimit.plumbing import ARM_INSTANCE
from drake_mmimit.scenario import DumpScenario, Scenario
from drake_mmimit.seeding import rng_for
from drake_mmimit.senses import ICUB_MODALITIES, ModalityNormalisation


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
) -> ExplorationRun:
    """Babbles N primitives on the iCub station and records S and A (section II-A)."""
    unknown = [m for m in modalities if m not in ICUB_MODALITIES]
    if unknown:
        raise ConfigError(f"modalities: unknown {unknown}, the station senses {list(ICUB_MODALITIES)}")
    if not modalities:
        raise ConfigError("modalities: expected at least one modality")
    primitives = sample_primitives(scenario, n_primitives)
    rig = StartRig(scenario, meshcat=meshcat)
    ports = rig.senses.modality_ports()
    validity = {m: p for m, p in rig.senses.validity_ports().items() if m in modalities}
    exploration = AddExploration(
        builder=rig.builder,
        primitives=primitives,
        modality_ports={m: ports[m] for m in modalities},
        velocity_input=rig.station.GetInputPort(f"{ARM_INSTANCE}.velocity"),
        timestamp_input=rig.station.GetInputPort(f"{ARM_INSTANCE}.command_timestamp"),
        validity_ports=validity,
        send_period=scenario.exploration.send_period,
        log_period=scenario.senses.tracker.period,
        applied_command=rig.station.GetOutputPort(f"{ARM_INSTANCE}.velocity_commanded"),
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
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    provenance = {
        "seed": scenario.random_seed,
        "n": primitives.N,
        "robot": "icub_left_arm",
        "scenario_yaml": DumpScenario(scenario),
    }
    return exploration.run(
        run.context,
        wall_seconds=run.wall_seconds,
        final_image=run.eye_image(),
        joint_names=K.ARM_JOINT_NAMES,
        joint_lower=lim[:, 0],
        joint_upper=lim[:, 1],
        normalisation=ModalityNormalisation(scenario),
        provenance=provenance,
    )


def explore(scenario: Scenario, n_primitives: int, **kwargs) -> SensorimotorDataset:
    """The paper's exploration phase on the iCub station: returns S and A as a dataset."""
    return run_exploration(scenario, n_primitives, **kwargs).dataset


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
        files["figure_4"] = str(
            write_bytes_atomic(out / "fig4_visual_trajectories.png", figure_4(run, demonstrated_px))
        )
    files["summary"] = str(out / "exploration.json")
    summary = {**run.summary(), "seed": run.dataset.seed, "files": files}
    write_json_atomic(out / "exploration.json", summary)
    return summary
