"""The exploration experiment (paper section II-A): babble, record S and A, draw Fig. 2/4.

``add_exploration`` wires a BabblingSource and a SensorimotorRecorder to any robot's
ports (no iCub assumption); ``explore`` runs it on the iCub station with its three senses.
"""

from __future__ import annotations

import dataclasses
import io
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from tqdm import tqdm

from drake_mmimit import icub_constants as K
from drake_mmimit.experiments.logs import PortLog
from drake_mmimit.exploration.babbling import ActuationPrimitives, BabblingSource
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.recorder import SensorimotorRecorder
from drake_mmimit.io import write_bytes_atomic, write_json_atomic
from drake_mmimit.seeding import rng_for
from drake_mmimit.senses import AddSenses
from drake_mmimit.station import ARM_INSTANCE, MakeStation, Scenario, scenario_dict

ICUB_MODALITIES = {"proprioception": 7, "vision": 2, "touch": 1}
NORMALISATION = {
    "proprioception": "(q - joint_lower) / (joint_upper - joint_lower), per joint",
    "vision": "hand centre in pixels / (image width, image height)",
    "touch": "p~: mean of the 60 fingertip taxels filtered over 0.2 s and thresholded, in {0, 1}",
}


def sample_primitives(scenario: Scenario, n_primitives: int) -> ActuationPrimitives:
    """The scenario's primitives: magnitudes from its seed, in rad/s."""
    ex = scenario.exploration
    if len(ex.vmin_deg_s) != len(ex.vmax_deg_s):
        raise ValueError("exploration.vmin_deg_s/vmax_deg_s: expected one value per joint in each")
    return ActuationPrimitives.sample(
        n_primitives,
        np.deg2rad(ex.vmin_deg_s),
        np.deg2rad(ex.vmax_deg_s),
        ex.duration,
        rng_for(scenario.random_seed, "babbling.primitives"),
        start=ex.start,
    )


def add_exploration(
    builder: DiagramBuilder,
    primitives: ActuationPrimitives,
    modality_ports: Mapping[str, object],
    velocity_input,
    timestamp_input=None,
    validity_ports: Mapping[str, object] | None = None,
    send_period: float = 0.05,
) -> tuple[BabblingSource, SensorimotorRecorder]:
    """Adds the babbling source and the recorder for any robot: ``modality_ports`` maps a
    modality name to the OutputPort that senses it (its size is the port's), the command
    goes to ``velocity_input`` (and its stamp to ``timestamp_input``)."""
    validity_ports = dict(validity_ports or {})
    babbling = builder.AddNamedSystem("babbling", BabblingSource(primitives, send_period))
    builder.Connect(babbling.GetOutputPort("velocity_command"), velocity_input)
    if timestamp_input is not None:
        builder.Connect(babbling.GetOutputPort("command_timestamp"), timestamp_input)
    sizes = {name: port.size() for name, port in modality_ports.items()}
    recorder = builder.AddNamedSystem(
        "recorder", SensorimotorRecorder(sizes, primitives.J, primitives, validity=list(validity_ports))
    )
    for name, port in modality_ports.items():
        builder.Connect(port, recorder.GetInputPort(name))
    for name, port in validity_ports.items():
        builder.Connect(port, recorder.GetInputPort(f"{name}_valid"))
    builder.Connect(babbling.GetOutputPort("velocity_command"), recorder.GetInputPort("velocity_command"))
    return babbling, recorder


def dataset_from_recorder(
    recorder: SensorimotorRecorder,
    context,
    joint_names: Sequence[str],
    joint_lower,
    joint_upper,
    duration: float,
    normalisation: Mapping[str, str],
    provenance: dict,
) -> SensorimotorDataset:
    rec = recorder.recorded(recorder.GetMyContextFromRoot(context))
    return SensorimotorDataset(
        blocks=rec["blocks"],
        A=rec["A"],
        joint_names=list(joint_names),
        joint_lower=np.asarray(joint_lower, float),
        joint_upper=np.asarray(joint_upper, float),
        duration=duration,
        normalisation={k: normalisation.get(k, "") for k in rec["blocks"]},
        valid=rec["valid"],
        return_blocks=rec["return_blocks"],
        A_return=rec["A_return"],
        return_valid=rec["return_valid"],
        provenance=[provenance],
    )


@dataclass
class ExplorationRun:
    """What one exploration run produced: the dataset and the logs its figures draw."""

    dataset: SensorimotorDataset
    primitives: ActuationPrimitives
    times: np.ndarray
    command: np.ndarray  # (T, J) rad/s
    hand_position: np.ndarray  # (T, 2) normalised
    hand_valid: np.ndarray  # (T,)
    touch: np.ndarray  # (T,)
    proprioception: np.ndarray  # (T, J)
    primitive_index: np.ndarray  # (T,)
    joint_positions: np.ndarray  # (T, J) rad
    wall_seconds: float
    image_size: tuple[int, int]  # (width, height) px of the camera the vision block was normalised by
    final_image: np.ndarray | None = None

    def summary(self) -> dict:
        d = self.dataset
        S_V = (
            d.blocks["vision"] * np.asarray(self.image_size, float)[:, None]
            if "vision" in d.blocks
            else np.zeros((2, 0))
        )
        lim = np.c_[d.joint_lower, d.joint_upper]
        q = self.joint_positions
        return {
            "n_primitives": d.N,
            "valid_columns": int(d.valid.sum()),
            "duration": d.duration,
            "touch_changes": int(np.count_nonzero(d.blocks["touch"])) if "touch" in d.blocks else None,
            "mean_abs_vision_displacement_px": float(np.abs(S_V).mean()) if S_V.size else None,
            "tracker_valid_fraction": float(self.hand_valid.mean()),
            "touch_fraction": float(self.touch.mean()),
            "joint_range_used_deg": np.rad2deg(q.max(axis=0) - q.min(axis=0)).round(2).tolist(),
            "within_joint_limits": bool(np.all(q >= lim[:, 0] - 1e-6) and np.all(q <= lim[:, 1] + 1e-6)),
            "simulated_seconds": float(self.times[-1]) if len(self.times) else 0.0,
            "wall_seconds": self.wall_seconds,
        }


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
        raise ValueError(f"modalities: unknown {unknown}, the station senses {list(ICUB_MODALITIES)}")
    if not modalities:
        raise ValueError("modalities: expected at least one modality")
    primitives = sample_primitives(scenario, n_primitives)
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario, meshcat=meshcat))
    senses = AddSenses(builder, station, scenario, meshcat=meshcat, export=False)
    sense_ports = {
        "proprioception": senses.proprioception.get_output_port(),
        "vision": senses.hand_tracker.GetOutputPort("hand_position"),
        "touch": senses.tactile_binarizer.GetOutputPort("touch"),
    }
    validity = {"vision": senses.hand_tracker.GetOutputPort("valid")} if "vision" in modalities else {}
    half = primitives.duration / 2
    send_period = half / np.ceil(half / scenario.exploration.send_period - 1e-9)  # a divisor of d/2
    babbling, recorder = add_exploration(
        builder,
        primitives,
        {m: sense_ports[m] for m in modalities},
        station.GetInputPort(f"{ARM_INSTANCE}.velocity_commanded"),
        station.GetInputPort(f"{ARM_INSTANCE}.command_timestamp"),
        validity,
        send_period,
    )
    # One log of everything the figures draw, at the tracker's rate.
    log = PortLog(
        builder,
        "exploration_log",
        {
            "command": babbling.GetOutputPort("velocity_command"),
            "hand_position": senses.hand_tracker.GetOutputPort("hand_position"),
            "hand_valid": senses.hand_tracker.GetOutputPort("valid"),
            "touch": senses.tactile_binarizer.GetOutputPort("touch"),
            "proprioception": senses.proprioception.get_output_port(),
            "primitive_index": babbling.GetOutputPort("primitive_index"),
            "joint_positions": station.GetOutputPort(f"{ARM_INSTANCE}.position_measured"),
        },
        scenario.senses.tracker.period,
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    # Past the last sample at t0_N + d, so that its event is processed.
    t_end = primitives.end_time + send_period
    step = primitives.duration / 2
    wall = time.perf_counter()
    ticks = np.arange(step, t_end + step, step)
    for t in tqdm(ticks, desc="babbling", unit="half-stroke", disable=not progress, leave=False):
        simulator.AdvanceTo(min(t, t_end))
    wall = time.perf_counter() - wall
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    provenance = {
        "seed": scenario.random_seed,
        "n": primitives.N,
        "scenario": scenario_dict(scenario),
        "exploration": dataclasses.asdict(scenario.exploration),
    }
    dataset = dataset_from_recorder(
        recorder, context, K.ARM_JOINT_NAMES, lim[:, 0], lim[:, 1], primitives.duration, NORMALISATION, provenance
    )
    logged = log.read(context)
    image = station.GetOutputPort("camera.rgb_image").Eval(station.GetMyContextFromRoot(context)).data[:, :, :3].copy()
    return ExplorationRun(
        dataset=dataset,
        primitives=primitives,
        times=logged["time"],
        command=logged["command"],
        hand_position=logged["hand_position"],
        hand_valid=logged["hand_valid"][:, 0] > 0.5,
        touch=logged["touch"][:, 0],
        proprioception=logged["proprioception"],
        primitive_index=logged["primitive_index"][:, 0].astype(int),
        joint_positions=logged["joint_positions"],
        image_size=(scenario.eye.camera.width, scenario.eye.camera.height),
        wall_seconds=wall,
        final_image=image,
    )


def explore(scenario: Scenario, n_primitives: int, **kwargs) -> SensorimotorDataset:
    """The paper's exploration phase on the iCub station: returns S and A as a dataset."""
    return run_exploration(scenario, n_primitives, **kwargs).dataset


# ---------------------------------------------------------------------------- figures
def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def figure_2(run: ExplorationRun, joints: Sequence[int] = (0, 3)) -> bytes:
    """Like the paper's Fig. 2: commands of two joints, hand trajectories in the image
    coloured by primitive, the touch signal, proprioception of two joints."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = run.dataset.joint_names
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    t = run.times
    for j in joints:
        ax[0, 0].step(t, np.rad2deg(run.command[:, j]), where="post", label=names[j])
    ax[0, 0].set(xlabel="time (s)", ylabel="velocity command (deg/s)", title="actuation primitives (Eq. 1)")
    ax[0, 0].legend()
    cmap = plt.get_cmap("tab20")
    for i in range(run.primitives.N):
        sel = (run.primitive_index == i) & run.hand_valid
        if sel.any():
            xy = run.hand_position[sel] * run.image_size
            ax[0, 1].plot(xy[:, 0], xy[:, 1], color=cmap(i % 20), lw=1.2)
    width, height = run.image_size
    ax[0, 1].set(
        xlim=(0, width),
        ylim=(height, 0),
        xlabel="x (px)",
        ylabel="y (px)",
        title="hand in the left eye's image",
    )
    ax[0, 1].set_aspect("equal")
    ax[1, 0].step(t, run.touch, where="post", color="k")
    ax[1, 0].set(xlabel="time (s)", ylabel="touch p~", ylim=(-0.1, 1.1), title="touch")
    for j in joints:
        ax[1, 1].plot(t, run.proprioception[:, j], label=names[j])
    ax[1, 1].set(xlabel="time (s)", ylabel="proprioception (normalised)", title="proprioception")
    ax[1, 1].legend()
    fig.tight_layout()
    data = _png(fig)
    plt.close(fig)
    return data


def figure_4(run: ExplorationRun) -> bytes:
    """Like the paper's Fig. 4: the explored visual trajectories, over the last eye image."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if run.final_image is not None:
        ax.imshow(run.final_image, alpha=0.45)
    cmap = plt.get_cmap("hsv")
    for i in range(run.primitives.N):
        sel = (run.primitive_index == i) & run.hand_valid
        if sel.any():
            xy = run.hand_position[sel] * run.image_size
            ax.plot(xy[:, 0], xy[:, 1], color=cmap(i / max(1, run.primitives.N)), alpha=0.6, lw=1.5)
    width, height = run.image_size
    ax.set(xlim=(0, width), ylim=(height, 0), title=f"explored visual trajectories (N = {run.primitives.N})")
    fig.tight_layout()
    data = _png(fig)
    plt.close(fig)
    return data


def write_exploration(run: ExplorationRun, out: str | Path) -> dict:
    """Writes dataset.npz, fig2_exploration.png, fig4_visual_trajectories.png and
    exploration.json into ``out``; returns the summary."""
    out = Path(out)
    files = {
        "dataset": str(run.dataset.save(out / "dataset.npz")),
        "figure_2": str(write_bytes_atomic(out / "fig2_exploration.png", figure_2(run))),
        "figure_4": str(write_bytes_atomic(out / "fig4_visual_trajectories.png", figure_4(run))),
    }
    summary = {**run.summary(), "seed": run.dataset.seed, "files": files}
    write_json_atomic(out / "exploration.json", summary)
    return summary
