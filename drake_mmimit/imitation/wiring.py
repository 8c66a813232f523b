"""The imitation phase (paper sections II-B and II-C) wired to any robot: the mirror of
:func:`~drake_mmimit.exploration.wiring.AddExploration`.

``AddImitation`` adds the references made from a demonstration (Drake's TrajectorySource
over its zero-order holds, a constant for each held joint), the controller (the range
search over what babbling learned, or any controller with the same slots, such as the
model-based :class:`~drake_mmimit.imitation.diffik.DiffIKImitationController`), the
missing-sense handling (a dead skin, touch inferred from proprioception) and a log, and
connects them to the ports the caller names. Nothing here knows the iCub:
:func:`drake_mmimit.pipelines.imitate.imitate` is its use on the iCub station, and
``tests/integration/test_second_robot.py`` another.

The slots, by port name: a controller's input ``<m>`` takes the sensed modality ``m``
(``modality_ports``), ``<m>_reference`` its reference, ``<m>_valid`` its validity
(``validity_ports``), and any other input a port of ``extra_inputs``; its outputs
``velocity`` and ``command_timestamp`` go to ``velocity_input`` and ``timestamp_input``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.inference import BlindEye, ModalityInference, StateInference
from drake_mmimit.imitation.state_inference import IMAGE_FROM_POSTURE, TOUCH_FROM_SENSES, StateInferenceCore
from drake_mmimit.imitation.timing import Lookahead, aim_where_pressed, lead_touch_rises
from drake_mmimit.logs import PortLog
from drake_mmimit.scenario import ImitationConfig

#: The rows a demonstration can give a reference for (proprioception's comes from the held joints).
DEMONSTRATED = ("vision", "fingertip", "fingertip_depth", "touch", "orientation")
#: The demonstrated quantities that say where the teacher's hand is seen (#23: aimed where it
#: pressed while a press is begun early).
VISUAL = ("vision", "fingertip", "fingertip_depth")


@dataclass
class Imitation:
    """The systems :func:`AddImitation` added, and what a caller reads of them after a run."""

    controller: LeafSystem
    references: dict[str, LeafSystem]
    rows: dict[str, list[int] | None]
    held: list[int]
    start: float
    period: float
    duration: float
    log: PortLog
    inference: ModalityInference | StateInference | None = None
    touch_dead: bool = False
    blind_eye: BlindEye | None = None
    lookahead: Lookahead = Lookahead()

    @property
    def searches(self) -> bool:
        """Whether the controller is the range search (it counts neighbours and void searches)."""
        return isinstance(self.controller, RangeSearchImitationController)

    @property
    def end_time(self) -> float:
        """When the run should stop: one control tick past the demonstration's end."""
        return self.start + self.duration + self.period + 1e-6

    def read(self, root_context) -> dict[str, np.ndarray]:
        """The log at the control ticks of the demonstration's span; ``time`` on the
        imitation's clock (0 at the demonstration's first valid sample)."""
        logged = self.log.read(root_context)
        t = logged["time"]
        ticks = (t >= self.start + self.period - 1e-9) & (t <= self.start + self.duration + 1e-9)
        out = {name: values[ticks] for name, values in logged.items()}
        out["time"] = t[ticks] - self.start
        return out

    def counters(self, root_context) -> dict[str, int]:
        """The range search's void searches, skipped ticks, columns learned while playing and
        control ticks spent probing (0 for other controllers)."""
        names = ("void_searches", "skipped_ticks", "learned_columns", "learning_ticks")
        if not self.searches:
            return dict.fromkeys(names, 0)
        context = self.controller.GetMyContextFromRoot(root_context)
        return {name: int(self.controller.GetOutputPort(name).Eval(context)[0]) for name in names}


def imitated_rows(settings: ImitationConfig, joint_names: Sequence[str]) -> tuple[dict, list[int]]:
    """The active rows (modality -> row indices, None for all) and the held joints' indices."""
    unknown = [n for n in settings.constrained_joints if n not in joint_names]
    if unknown:
        raise ConfigError(f"constrained_joints: {unknown} are not joints of the robot {list(joint_names)}")
    held = [list(joint_names).index(n) for n in settings.constrained_joints]
    rows: dict[str, list[int] | None] = {}
    if "proprioception" in settings.modalities:
        rows["proprioception"] = held
    for name in DEMONSTRATED:
        if name in settings.modalities:
            rows[name] = None
    return rows, held


def _references(
    builder, demonstration, rows, held, start, start_proprioception, lookahead: Lookahead, suffix: str = "reference"
) -> dict[str, LeafSystem]:
    references = {}
    touch = None  # the touch reference at its own time and as read ahead, on its breaks
    if "touch" in rows and demonstration.touch is not None:
        breaks, at_own_time = demonstration.reference("touch", start=start - lookahead.references_s)
        onsets = None
        if lookahead.press_s > 0.0:
            # The teacher's keys went down at its key events (the samples' clock), on the breaks'.
            shift = breaks[0] - demonstration.times[demonstration.first_valid()]
            onsets = np.array([e.on for e in demonstration.key_events]) + shift
        _, led = lead_touch_rises(breaks, at_own_time, lookahead.press_s, onsets)
        touch = (breaks, at_own_time, led)
    for name in DEMONSTRATED:
        if name in rows:
            if getattr(demonstration, name, None) is None:
                raise DatasetError(f"{name}: the demonstration has none recorded (imitate without it)")
            # Read ahead: the reference at t is the demonstration's at t + the lead (#23).
            if name == "touch":
                breaks, _, values = touch
            else:
                breaks, values = demonstration.reference(name, start=start - lookahead.references_s)
                if touch is not None and name in VISUAL:  # a press begun early aims where the teacher's was
                    values = aim_where_pressed(values, touch[1], touch[2])
            trajectory = PiecewisePolynomial.ZeroOrderHold(breaks, values)
            references[name] = builder.AddNamedSystem(f"{name}_{suffix}", TrajectorySource(trajectory))
    if "proprioception" in rows:
        if start_proprioception is None:
            raise ConfigError("start_proprioception: expected the start posture (normalised) to hold joints at")
        q_star = np.asarray(start_proprioception, float)[held]  # held at their start angles (paper III)
        references["proprioception"] = builder.AddNamedSystem(f"proprioception_{suffix}", ConstantVectorSource(q_star))
    return references


def _touch_source(builder, dataset, settings, modality_ports, start) -> tuple[OutputPort | None, object]:
    """What the controller's touch input reads: the skin, nothing (dead skin), or the touch
    inferred from proprioception (paper II-C)."""
    if not settings.dead_skin:
        return modality_ports.get("touch"), None
    if not settings.infer_touch:
        return builder.AddNamedSystem("dead_skin", ConstantVectorSource([0.0])).get_output_port(), None
    if dataset is None or "proprioception" not in modality_ports:
        raise ConfigError("infer_touch: expected a dataset and a proprioception port to infer touch from")
    if settings.inference_method == "state":  # issue #31: the state, from the senses left
        sources = {m: w for m, w in TOUCH_FROM_SENSES.source.items() if m in modality_ports}
        core = StateInferenceCore.from_dataset(
            dataset, sources, "touch", method=TOUCH_FROM_SENSES.method, k=TOUCH_FROM_SENSES.k
        )
        sizes = {m: dataset.blocks[m].shape[0] for m in sources}
        inference = builder.AddNamedSystem(
            "touch_inference", StateInference(core, sizes, "touch", binary=True, period=settings.period, start=start)
        )
        for m in sources:
            builder.Connect(modality_ports[m], inference.GetInputPort(m))
        return inference.GetOutputPort("touch_inferred"), inference
    inference = builder.AddNamedSystem(
        "touch_inference",
        ModalityInference(
            dataset, {"proprioception": None}, "touch", settings.inference, period=settings.period, start=start
        ),
    )
    builder.Connect(modality_ports["proprioception"], inference.GetInputPort("proprioception"))
    return inference.GetOutputPort("touch_inferred"), inference


def _blind_eye(builder, dataset, settings, demonstration, modality_ports, validity_ports, start):
    """With ``settings.blind_s`` > 0, the eye blind from that long before to that long after
    each teacher key-down (issue #31): the visual senses the controller reads (and their
    validity) pass through a :class:`BlindEye` that infers them from proprioception there.
    Returns the ports to read from then on and the BlindEye (None when not blind)."""
    if settings.blind_s <= 0:
        return modality_ports, validity_ports, None
    visual = [m for m in IMAGE_FROM_POSTURE.targets if m in modality_ports]
    if dataset is None or "proprioception" not in modality_ports or not visual:
        raise ConfigError("blind_s: expected a dataset, proprioception and the eye's fingertip to stand in for")
    presses = demonstration.presses()
    if not presses:
        raise ConfigError("blind_s: expected a demonstration with key presses to be blind around")
    stretches = [(start + p.on - settings.blind_s, start + p.on + settings.blind_s) for p in presses]
    states = dataset.states(["proprioception", *visual])
    J = dataset.blocks["proprioception"].shape[0]
    core = StateInferenceCore(states[:J], states[J:], method=IMAGE_FROM_POSTURE.method, k=IMAGE_FROM_POSTURE.k)
    sizes = {m: dataset.blocks[m].shape[0] for m in visual}
    eye = builder.AddNamedSystem("blind_eye", BlindEye(core, J, sizes, stretches))
    builder.Connect(modality_ports["proprioception"], eye.GetInputPort("proprioception"))
    ports, valid = dict(modality_ports), dict(validity_ports)
    for m in visual:
        builder.Connect(modality_ports[m], eye.GetInputPort(m))
        if m in validity_ports:
            builder.Connect(validity_ports[m], eye.GetInputPort(f"{m}_valid"))
        else:
            builder.Connect(
                builder.AddSystem(ConstantVectorSource([1.0])).get_output_port(), eye.GetInputPort(f"{m}_valid")
            )
        ports[m] = eye.GetOutputPort(m)
        if m in validity_ports:
            valid[m] = eye.GetOutputPort(f"{m}_valid")
    return ports, valid, eye


def _connect_slots(builder, controller, modality_ports, validity_ports, references, extra_inputs, touch) -> None:
    for k in range(controller.num_input_ports()):
        port = controller.get_input_port(k)
        name = port.get_name()
        if name == "touch" and touch is not None:
            source = touch
        elif name in modality_ports:
            source = modality_ports[name]
        elif name.endswith("_reference") and name.removesuffix("_reference") in references:
            source = references[name.removesuffix("_reference")].get_output_port()
        elif name.endswith("_valid") and name.removesuffix("_valid") in validity_ports:
            source = validity_ports[name.removesuffix("_valid")]
        elif name in extra_inputs:
            source = extra_inputs[name]
        else:
            raise ConfigError(f"controller input {name!r}: no port to connect it to (give it in extra_inputs)")
        builder.Connect(source, port)


def AddImitation(
    *,
    builder: DiagramBuilder,
    dataset: SensorimotorDataset | None,
    demonstration: Demonstration,
    modality_ports: Mapping[str, OutputPort],
    velocity_input: InputPort,
    settings: ImitationConfig,
    timestamp_input: InputPort | None = None,
    validity_ports: Mapping[str, OutputPort] | None = None,
    joint_names: Sequence[str] | None = None,
    start_proprioception: Sequence[float] | None = None,
    controller: LeafSystem | None = None,
    extra_inputs: Mapping[str, OutputPort] | None = None,
    log_ports: Mapping[str, OutputPort] | None = None,
    velocity_range: tuple[Sequence[float], Sequence[float]] | None = None,
    seed: int = 0,
    lookahead: Lookahead | None = None,
) -> Imitation:
    """Adds the imitation of ``demonstration`` for any robot (see the module doc).

    ``settings`` says what is imitated (``modalities``; ``constrained_joints`` among
    ``joint_names``, default the dataset's, each held at its ``start_proprioception``), how
    (``search``, ``period``, ``send_period``, ``start_s``) and the faults (``dead_skin``,
    ``infer_touch``). ``controller``: a controller with the same slots in place of the range
    search over ``dataset`` (which may then be None). Every sensed modality, its validity,
    every reference, the controller's neighbours and the inferred touch are logged at the
    control period, with ``log_ports`` beside them (:meth:`Imitation.read`). With
    ``settings.learning`` enabled the range search learns while playing, its probes within
    ``velocity_range`` ((vmin, vmax) rad/s per joint: babbling's) drawn from ``seed``. With the
    press a phase of its own (``settings.search.press.mode`` "phase") the controller also hears:
    ``extra_inputs["hearing"]``, the notes sounding (one value per key, 1 sounding).
    ``lookahead`` (:class:`~drake_mmimit.imitation.timing.Lookahead`, #23): the controller reads
    its references that far ahead (default none: the paper's playback).
    """
    validity_ports = dict(validity_ports or {})
    extra_inputs = dict(extra_inputs or {})
    if controller is None and dataset is None:
        raise DatasetError("dataset: the range-search controller needs one (babble first)")
    names = list(joint_names if joint_names is not None else dataset.joint_names if dataset is not None else [])
    rows, held = imitated_rows(settings, names)
    # A dead skin needs no touch port (the controller reads zero or the inferred touch).
    missing = [m for m in rows if m not in modality_ports and not (m == "touch" and settings.dead_skin)]
    if missing:
        raise ConfigError(f"modality_ports: expected a port for each imitated modality, missing {missing}")
    start, period = settings.start_s, settings.period
    lookahead = lookahead or Lookahead()
    eye_ports, eye_valid = dict(modality_ports), dict(validity_ports)
    modality_ports, validity_ports, blind = _blind_eye(
        builder, dataset, settings, demonstration, modality_ports, validity_ports, start
    )
    if settings.deaf and "hearing" in extra_inputs:  # issue #31: nothing heard
        silence = np.zeros(extra_inputs["hearing"].size())
        extra_inputs["hearing"] = builder.AddNamedSystem("deaf", ConstantVectorSource(silence)).get_output_port()
    references = _references(builder, demonstration, rows, held, start, start_proprioception, lookahead)
    touch, inference = (
        _touch_source(builder, dataset, settings, modality_ports, start) if "touch" in rows else (None, None)
    )
    if controller is None:
        if settings.search.press.mode == "phase" and "hearing" not in extra_inputs:
            raise ConfigError("extra_inputs: expected 'hearing' (the notes the robot hears) for press.mode 'phase'")
        controller = RangeSearchImitationController(
            dataset,
            rows,
            settings.search,
            period=period,
            send_period=settings.send_period,
            start=start,
            validity=[m for m in validity_ports if m in rows],
            learning=settings.learning,
            velocity_range=velocity_range,
            held=held,
            seed=seed,
            hearing_size=extra_inputs["hearing"].size() if "hearing" in extra_inputs else 1,
            deaf=settings.deaf,
        )
    builder.AddNamedSystem("imitation_controller", controller)
    _connect_slots(builder, controller, modality_ports, validity_ports, references, extra_inputs, touch)
    builder.Connect(controller.GetOutputPort("velocity"), velocity_input)
    if timestamp_input is not None:
        builder.Connect(controller.GetOutputPort("command_timestamp"), timestamp_input)

    ports = {**dict(modality_ports), **{f"{m}_valid": p for m, p in validity_ports.items()}}
    # The log keeps the teacher's references at their own time (what the errors and figures
    # compare with); a controller reading ahead reads its own, shifted sources.
    teacher = references
    if lookahead != Lookahead():
        teacher = _references(builder, demonstration, rows, held, start, start_proprioception, Lookahead(), "teacher")
    ports |= {f"{m}_reference": s.get_output_port() for m, s in teacher.items()}
    if isinstance(controller, RangeSearchImitationController):
        ports["neighbours"] = controller.GetOutputPort("num_neighbours")
        ports["press_phase"] = controller.GetOutputPort("press_phase")
        if settings.learning.enabled:
            ports["learned_columns"] = controller.GetOutputPort("learned_columns")
            ports["learning_ticks"] = controller.GetOutputPort("learning_ticks")
    if inference is not None:
        ports["touch_inferred"] = inference.GetOutputPort("touch_inferred")
    if blind is not None:  # what the eye rendered beside what was inferred (issue #31)
        ports["blind"] = blind.GetOutputPort("blind")
        for m in IMAGE_FROM_POSTURE.targets:
            if m in eye_ports:
                ports[f"{m}_eye"] = eye_ports[m]
                ports[f"{m}_inferred"] = blind.GetOutputPort(f"{m}_inferred")
                if m in eye_valid:
                    ports[f"{m}_eye_valid"] = eye_valid[m]
    ports |= dict(log_ports or {})
    log = PortLog(builder, "imitation_log", ports, period)
    return Imitation(
        controller=controller,
        references=references,
        rows=rows,
        held=held,
        start=start,
        period=period,
        duration=demonstration.duration,
        log=log,
        inference=inference,
        touch_dead=settings.dead_skin and "touch" in rows,
        blind_eye=blind,
        lookahead=lookahead,
    )
