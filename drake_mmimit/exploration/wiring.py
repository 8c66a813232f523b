"""The exploration phase (paper section II-A) wired to any robot.

``AddExploration`` adds a :class:`BabblingSource` and a :class:`SensorimotorRecorder` to a
builder and connects them to the ports the caller names: a velocity input and one output
port per sensed modality. Nothing here knows the iCub; ``drake_mmimit.pipelines.explore``
is its use on the iCub station, and ``tests/integration/test_second_robot.py`` another.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.recorder import SensorimotorRecorder
from drake_mmimit.logs import PortLog
from drake_mmimit.naming import add_named, check_prefix, prefixed
from drake_mmimit.perception.proprioception import denormalise_joints


def send_period_for(duration: float, requested: float) -> float:
    """The period the babbling source sends at: the largest divisor of d/2 that is no longer
    than ``requested``, so that every primitive boundary (t0_i + k d/2) is a send tick.
    E.g. d = 2 s and 0.05 s give 0.05 s; d = 1.5 s and 0.2 s give 0.1875 s."""
    if not duration > 0:
        raise ConfigError(f"duration: expected d > 0 s, got {duration}")
    half = duration / 2
    if not 0 < requested <= half:
        raise ConfigError(f"send_period: expected in (0, d/2 = {half}] s, got {requested}")
    return half / np.ceil(half / requested - 1e-9)


@dataclass
class ExplorationRun:
    """What one exploration run produced: the dataset and the logs its figures draw.

    ``signals`` holds each modality as logged (T x rows, normalised as in the dataset),
    ``signal_valid`` the validity of those that have one (T,); ``command`` is the velocity
    command as the robot applied it when the caller logged that port (T x J, rad/s).
    """

    dataset: SensorimotorDataset
    primitives: ActuationPrimitives
    times: np.ndarray
    command: np.ndarray
    primitive_index: np.ndarray
    signals: dict[str, np.ndarray]
    signal_valid: dict[str, np.ndarray] = field(default_factory=dict)
    wall_seconds: float = 0.0
    final_image: np.ndarray | None = None

    @property
    def image_size(self) -> tuple[int, int] | None:
        """(width, height) px of the camera the vision block was normalised by, if any."""
        vision = self.dataset.normalisation.get("vision", {})
        return (int(vision["width"]), int(vision["height"])) if "width" in vision else None

    def valid(self, modality: str) -> np.ndarray:
        """(T,) True where ``modality``'s sample was valid (always, if it has no validity)."""
        return self.signal_valid.get(modality, np.ones(len(self.times), bool))

    @property
    def joint_positions(self) -> np.ndarray | None:
        """(T, J) rad, from the logged proprioception and the dataset's joint limits."""
        if "proprioception" not in self.signals:
            return None
        return denormalise_joints(self.signals["proprioception"], self.dataset.joint_lower, self.dataset.joint_upper)

    @staticmethod
    def concatenate(
        runs: Sequence[ExplorationRun], primitives: ActuationPrimitives, *, provenance: dict, wall_seconds: float
    ) -> ExplorationRun:
        """One run of the segments ``runs`` (babbled one after another, each on a clock of its
        own from its start): their columns in order, their logs on one clock (each segment's
        times one log period after the previous segment's last), ``primitives`` the whole
        draw."""
        offset, times, index, first = 0.0, [], [], 0
        for run in runs:
            times.append(run.times + offset)
            index.append(run.primitive_index + first)
            if len(run.times) > 1:  # the next segment's first sample one log period later
                offset = float(times[-1][-1] + run.times[1] - run.times[0])
            first += run.dataset.N
        datasets = [r.dataset for r in runs]
        return ExplorationRun(
            dataset=SensorimotorDataset.concatenate(datasets, provenance=[provenance]),
            primitives=primitives,
            times=np.concatenate(times),
            command=np.vstack([r.command for r in runs]),
            primitive_index=np.concatenate(index),
            signals={m: np.vstack([r.signals[m] for r in runs]) for m in runs[0].signals},
            signal_valid={m: np.concatenate([r.signal_valid[m] for r in runs]) for m in runs[0].signal_valid},
            wall_seconds=wall_seconds,
            final_image=runs[-1].final_image,
        )

    def summary(self) -> dict:
        d = self.dataset
        out = {
            "n_primitives": d.N,
            "num_joints": d.J,
            "modalities": d.modalities,
            "valid_columns": int(d.valid.sum()),
            "duration": d.duration,
            "simulated_seconds": float(self.times[-1]) if len(self.times) else 0.0,
            "wall_seconds": self.wall_seconds,
        }
        if "touch" in d.blocks:
            touch = self.signals["touch"][:, 0]
            # Primitives whose first half changed p~ (a column of S_T that is not 0), and
            # the on/off switches of p~ in the log (several per primitive are possible).
            out["primitives_changing_touch"] = int(np.count_nonzero(d.blocks["touch"]))
            out["touch_transitions_in_log"] = int(np.count_nonzero(np.diff(touch)))
            out["touch_fraction"] = float(touch.mean())
        if "vision" in d.blocks and self.image_size is not None:
            S_V = d.blocks["vision"] * np.asarray(self.image_size, float)[:, None]
            out["mean_abs_vision_displacement_px"] = float(np.abs(S_V).mean())
            out["tracker_valid_fraction"] = float(self.valid("vision").mean())
        q = self.joint_positions
        if q is not None:
            lo, hi = d.joint_lower, d.joint_upper
            out["joint_range_used_deg"] = np.rad2deg(q.max(axis=0) - q.min(axis=0)).round(2).tolist()
            # The command's desired position is clamped at each limit; the servo may pass it
            # by its following error before the plant's (compliant) limit stops it.
            tol = np.deg2rad(LIMIT_OVERSHOOT_DEG)
            out["within_joint_limits"] = bool(np.all(q >= lo - tol) and np.all(q <= hi + tol))
            out["worst_limit_overshoot_deg"] = float(np.rad2deg(max(0.0, (lo - q).max(), (q - hi).max())))
        return out


#: how far past a joint limit the servo may carry a joint (deg) and still be "within" it:
#: the velocity interface clamps the desired position at the limit, and the PD servo's
#: following error carries the joint past it by up to 0.07 deg (measured: babbling seed 0,
#: N = 50, with the start jittered 0.6 deg towards the wrist yaw's limit)
LIMIT_OVERSHOOT_DEG = 0.2


@dataclass
class Exploration:
    """The systems :func:`AddExploration` added, and the period the source sends at."""

    babbling: BabblingSource
    recorder: SensorimotorRecorder
    send_period: float
    log: PortLog | None
    modalities: tuple[str, ...]
    validity: tuple[str, ...]

    def dataset(self, root_context: Context, **kwargs) -> SensorimotorDataset:
        """The recorder's dataset (see :meth:`SensorimotorRecorder.dataset` for ``kwargs``)."""
        return self.recorder.dataset(root_context, **kwargs)

    def run(self, root_context: Context, *, wall_seconds: float = 0.0, final_image=None, **kwargs) -> ExplorationRun:
        """The dataset and the logs (AddExploration with ``log_period``) as one ExplorationRun."""
        if self.log is None:
            raise ConfigError("log_period: expected AddExploration(..., log_period=...) to log the run")
        logged = self.log.read(root_context)
        return ExplorationRun(
            dataset=self.dataset(root_context, **kwargs),
            primitives=self.babbling.primitives,
            times=logged["time"],
            command=logged["command"],
            primitive_index=logged["primitive_index"][:, 0].astype(int),
            signals={m: logged[m] for m in self.modalities},
            signal_valid={m: logged[f"{m}_valid"][:, 0] > 0.5 for m in self.validity},
            wall_seconds=wall_seconds,
            final_image=final_image,
        )


def AddExploration(
    *,
    builder: DiagramBuilder,
    primitives: ActuationPrimitives,
    modality_ports: Mapping[str, OutputPort],
    velocity_input: InputPort,
    timestamp_input: InputPort | None = None,
    validity_ports: Mapping[str, OutputPort] | None = None,
    send_period: float = 0.05,
    log_period: float | None = None,
    applied_command: OutputPort | None = None,
    prefix: str = "",
) -> Exploration:
    """Adds the babbling source and the recorder for any robot.

    ``modality_ports`` maps a modality name to the OutputPort that senses it (its size is
    the port's); the command goes to ``velocity_input`` and its stamp to
    ``timestamp_input`` (for a velocity interface with a timeout). ``send_period`` is
    rounded down to a divisor of d/2 (:func:`send_period_for`; the result is
    ``Exploration.send_period``). With ``log_period``, every modality, its validity, the
    command (``applied_command``, the robot's echo of what it applied, if given; else the
    source's) and the primitive index are logged for :meth:`Exploration.run`. ``prefix`` names
    every system added (``"<prefix>.babbling"``, ...), so that two rigs build in one diagram.
    """
    check_prefix(prefix)
    if not modality_ports:
        raise ConfigError("modality_ports: expected at least one modality")
    validity_ports = dict(validity_ports or {})
    unknown = [m for m in validity_ports if m not in modality_ports]
    if unknown:
        raise ConfigError(f"validity_ports: {unknown} are not modalities {list(modality_ports)}")
    if velocity_input.size() != primitives.J:
        raise ConfigError(
            f"velocity_input: expected a {primitives.J}-vector (one velocity per primitive joint), "
            f"got a {velocity_input.size()}-vector"
        )
    invalid = [m for m, p in validity_ports.items() if p.size() != 1]
    if invalid:
        raise ConfigError(f"validity_ports: expected 1-vectors (1 = valid), got {invalid} of other sizes")
    period = send_period_for(primitives.duration, send_period)
    babbling = add_named(builder, prefixed(prefix, "babbling"), BabblingSource(primitives, period))
    builder.Connect(babbling.GetOutputPort("velocity"), velocity_input)
    if timestamp_input is not None:
        builder.Connect(babbling.GetOutputPort("command_timestamp"), timestamp_input)
    sizes = {name: port.size() for name, port in modality_ports.items()}
    recorder = add_named(
        builder,
        prefixed(prefix, "recorder"),
        SensorimotorRecorder(sizes, primitives.J, primitives, validity=list(validity_ports)),
    )
    for name, port in modality_ports.items():
        builder.Connect(port, recorder.GetInputPort(name))
    for name, port in validity_ports.items():
        builder.Connect(port, recorder.GetInputPort(f"{name}_valid"))
    builder.Connect(babbling.GetOutputPort("velocity"), recorder.GetInputPort("velocity"))
    log = None
    if log_period is not None:
        ports = {
            "command": applied_command if applied_command is not None else babbling.GetOutputPort("velocity"),
            "primitive_index": babbling.GetOutputPort("primitive_index"),
            **dict(modality_ports),
            **{f"{m}_valid": p for m, p in validity_ports.items()},
        }
        log = PortLog(builder, prefixed(prefix, "exploration_log"), ports, log_period)
    return Exploration(babbling, recorder, period, log, tuple(modality_ports), tuple(validity_ports))
