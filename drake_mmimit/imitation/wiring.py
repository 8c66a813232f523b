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

What the iCub's ``imitate`` did beyond wiring happens here, for any caller: the settings are
validated, every port's size and name checked (a one-line :class:`ConfigError` naming it), the
start posture checked to be normalised, the references read ahead by the variant's
lookahead (:func:`imitation_lookahead`, paper II-B's playback led by the arm's learned lag), and,
for a demonstration at a tempo, the range search's press made at the teacher's pace as the
demonstration recorded it (:func:`press_at_tempo`; the model-based baseline's heights are
:func:`baseline_heights`).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, LeafSystem, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.diffik import (
    MAX_PAD_SPEED_M_S,
    TEMPO_GAIN_PER_S,
    TEMPO_PRESS_DEPTH_M,
    DiffIKImitationController,
)
from drake_mmimit.imitation.inference import BlindEye, ModalityInference, StateInference
from drake_mmimit.imitation.servo import TeacherPace, teacher_pace
from drake_mmimit.imitation.servo_controller import LearnedServoController
from drake_mmimit.imitation.state_inference import IMAGE_FROM_POSTURE, TOUCH_FROM_SENSES, StateInferenceCore
from drake_mmimit.imitation.timing import (
    Lookahead,
    aim_where_pressed,
    lead_touch_rises,
    read_ahead,
    response_lag_s,
)
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.logs import PortLog
from drake_mmimit.naming import add_named, check_ports_in_builder, check_prefix, in_builder, prefixed
from drake_mmimit.scenario import DemonstrationConfig, ImitationConfig
from drake_mmimit.teacher import TeacherPiece, teacher_speeds

#: The rows a demonstration can give a reference for (proprioception's comes from the held joints).
DEMONSTRATED = ("vision", "fingertip", "fingertip_depth", "touch", "orientation")
#: The controllers over what babbling learned (they count neighbours and void searches).
LEARNED_CONTROLLERS = (RangeSearchImitationController, LearnedServoController)
#: The demonstrated quantities that say where the teacher's hand is seen (aimed where it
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
    #: The settings the controller was built with (at a tempo, the press at the teacher's pace).
    settings: ImitationConfig | None = None

    @property
    def searches(self) -> bool:
        """Whether the controller is the range search (it counts neighbours and void searches)."""
        return isinstance(self.controller, LEARNED_CONTROLLERS)

    @property
    def end_time(self) -> float:
        """When the run should stop: one control tick past the demonstration's end."""
        return self.start + self.duration + self.period + 1e-6

    def read(self, root_context: Context) -> dict[str, np.ndarray]:
        """The log at the control ticks of the demonstration's span; ``time`` on the
        imitation's clock (0 at the demonstration's first valid sample)."""
        logged = self.log.read(root_context)
        t = logged["time"]
        ticks = (t >= self.start + self.period - 1e-9) & (t <= self.start + self.duration + 1e-9)
        out = {name: values[ticks] for name, values in logged.items()}
        out["time"] = t[ticks] - self.start
        return out

    def counters(self, root_context: Context) -> dict[str, int]:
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
    builder,
    demonstration,
    rows,
    held,
    start,
    start_proprioception,
    lookahead: Lookahead,
    suffix: str = "reference",
    prefix: str = "",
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
            # Read ahead: the reference at t is the demonstration's at t + the lead.
            if name == "touch":
                breaks, _, values = touch
            else:
                breaks, values = demonstration.reference(name, start=start - lookahead.references_s)
                if name in VISUAL:  # where the teacher's hand is seen: read further ahead between presses, if asked
                    values = read_ahead(breaks, values, lookahead.visual_s, None if touch is None else touch[2])
                if touch is not None and name in VISUAL:  # a press begun early aims where the teacher's was
                    values = aim_where_pressed(values, touch[1], touch[2])
            trajectory = PiecewisePolynomial.ZeroOrderHold(breaks, values)
            references[name] = add_named(builder, prefixed(prefix, f"{name}_{suffix}"), TrajectorySource(trajectory))
    if "proprioception" in rows:
        if start_proprioception is None:
            raise ConfigError("start_proprioception: expected the start posture (normalised) to hold joints at")
        q_star = np.asarray(start_proprioception, float)[held]  # held at their start angles (paper III)
        references["proprioception"] = add_named(
            builder, prefixed(prefix, f"proprioception_{suffix}"), ConstantVectorSource(q_star)
        )
    return references


def _touch_source(builder, dataset, settings, modality_ports, start, prefix="") -> tuple[OutputPort | None, object]:
    """What the controller's touch input reads: the skin, nothing (dead skin), or the touch
    inferred from proprioception (paper II-C)."""
    if not settings.dead_skin:
        return modality_ports.get("touch"), None
    if not settings.infer_touch:
        return add_named(builder, prefixed(prefix, "dead_skin"), ConstantVectorSource([0.0])).get_output_port(), None
    if dataset is None or "proprioception" not in modality_ports:
        raise ConfigError("infer_touch: expected a dataset and a proprioception port to infer touch from")
    if settings.inference_method == "state":  # the state, from the senses left
        sources = {m: w for m, w in TOUCH_FROM_SENSES.source.items() if m in modality_ports}
        core = StateInferenceCore.from_dataset(
            dataset, sources, "touch", method=TOUCH_FROM_SENSES.method, k=TOUCH_FROM_SENSES.k
        )
        sizes = {m: dataset.blocks[m].shape[0] for m in sources}
        inference = add_named(
            builder,
            prefixed(prefix, "touch_inference"),
            StateInference(core, sizes, "touch", binary=True, period=settings.period, start=start),
        )
        for m in sources:
            builder.Connect(modality_ports[m], inference.GetInputPort(m))
        return inference.GetOutputPort("touch_inferred"), inference
    inference = add_named(
        builder,
        prefixed(prefix, "touch_inference"),
        ModalityInference(
            dataset, {"proprioception": None}, "touch", settings.inference, period=settings.period, start=start
        ),
    )
    builder.Connect(modality_ports["proprioception"], inference.GetInputPort("proprioception"))
    return inference.GetOutputPort("touch_inferred"), inference


def _blind_eye(builder, dataset, settings, demonstration, modality_ports, validity_ports, start, prefix=""):
    """With ``settings.blind_s`` > 0, the eye blind from that long before to that long after
    each teacher key-down: the visual senses the controller reads (and their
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
    eye = add_named(builder, prefixed(prefix, "blind_eye"), BlindEye(core, J, sizes, stretches))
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
    slots = []
    for k in range(controller.num_input_ports()):
        port = controller.get_input_port(k)
        name = port.get_name()
        if name == "touch" and touch is not None:
            source = touch
        elif name in modality_ports:
            source = modality_ports[name]
        elif name.endswith("_reference") and name.removesuffix("_reference") in references:
            source = references[name.removesuffix("_reference")]
        elif name.endswith("_valid") and name.removesuffix("_valid") in validity_ports:
            source = validity_ports[name.removesuffix("_valid")]
        elif name in extra_inputs:
            source = extra_inputs[name]
        else:
            raise ConfigError(f"controller input {name!r}: no port to connect it to (give it in extra_inputs)")
        if source.size() != port.size():
            raise ConfigError(
                f"controller input {name!r}: expected a {port.size()}-vector, got a {source.size()}-vector"
            )
        slots.append((name, source, port))
    # Every port checked before any is connected (Drake's own refusal is a paragraph).
    for name, source, _ in slots:
        owner = source.get_system().get_name()
        if owner != controller.get_name() and not builder.HasSubsystemNamed(owner):
            raise ConfigError(
                f"controller input {name!r}: its source {source.get_name()!r} is on {owner!r}, "
                "a system not in this builder (add it to the builder first)"
            )
    for _, source, port in slots:
        builder.Connect(source, port)


def imitation_lookahead(settings: ImitationConfig, dataset, controller: LeafSystem | None) -> Lookahead:
    """How far ahead the controller reads its references: none with ``lookahead`` "off";
    with "learned", one control period plus the arm's response lag learned from ``dataset``'s
    babbling for the range search (the learned servo's touch rises further by its descent, if it
    leads them, and at a tempo its visual references by its loop's lag between presses), and one
    period, its touch rises its descent time further and its visual references its lateral lead,
    for the model-based baseline (``controller`` a DiffIKImitationController, calibrated from its
    own model). What :func:`AddImitation` reads ahead by when it is given no ``lookahead``."""
    im = settings
    if im.lookahead == "off":
        return Lookahead()
    if isinstance(controller, DiffIKImitationController):
        # Its servo's lag (one period at the slow task's gain); the touch rises further by the
        # time its pad takes to come down from above the keys to its press.
        planner = controller.planner
        return Lookahead(
            references_s=planner.tracking_lag_s(), press_s=planner.press_lead_s(), visual_s=planner.lateral_lead_s()
        )
    if dataset is None:
        return Lookahead(references_s=im.period)
    if isinstance(controller, LearnedServoController):  # its touch rises by its own descent
        return Lookahead(
            references_s=im.period + response_lag_s(dataset),
            press_s=controller.press_lead_s(),
            visual_s=controller.lateral_lead_s(),
        )
    return Lookahead(references_s=im.period + response_lag_s(dataset))


def check_start_proprioception(start_proprioception, joint_names: Sequence[str]) -> np.ndarray:
    """The start posture as :func:`AddImitation` takes it: one value per joint of the robot,
    normalised to [0, 1] ((q - lower) / (upper - lower), paper II-A;
    :func:`~drake_mmimit.perception.proprioception.normalise_joints`), refused in one line
    otherwise (none given, or a posture in degrees or radians, not in [0, 1])."""
    if start_proprioception is None:
        raise ConfigError("start_proprioception: expected the start posture (normalised) to hold joints at")
    q = np.asarray(start_proprioception, float).ravel()
    if len(q) != len(joint_names):
        raise ConfigError(
            f"start_proprioception: expected {len(joint_names)} values (one per joint {list(joint_names)}), "
            f"got {len(q)}"
        )
    if not np.all(np.isfinite(q) & (q >= 0.0) & (q <= 1.0)):
        raise ConfigError(
            "start_proprioception: expected the posture normalised to [0, 1] per joint "
            f"((q - lower) / (upper - lower), not degrees or radians), got values in [{q.min():g}, {q.max():g}]"
        )
    return q


class _Ports(NamedTuple):
    """The ports a caller of :func:`AddImitation` names: the sensed modalities, their validity,
    the extra inputs, its own references, what to log beside the rest, and the robot's velocity
    and timestamp inputs."""

    modality: dict[str, OutputPort]
    validity: dict[str, OutputPort]
    extra: dict[str, OutputPort]
    own: dict[str, OutputPort]
    log: dict[str, OutputPort]
    velocity: InputPort
    timestamp: InputPort | None

    def named(self) -> dict[str, dict[str, OutputPort]]:
        """Each mapping of ports by the argument that gave it."""
        return {
            "modality_ports": self.modality,
            "validity_ports": self.validity,
            "references": self.own,
            "extra_inputs": self.extra,
            "log_ports": self.log,
        }


def _check_ports(builder_has, dataset, rows, ports: _Ports, keys, velocity_range=None) -> None:
    """Every port the caller names is known and of its size (one line naming it)."""
    modality_ports, validity_ports, references, extra_inputs = ports.modality, ports.validity, ports.own, ports.extra
    velocity_input = ports.velocity
    owner = velocity_input.get_system()
    if not builder_has(owner):
        raise ConfigError(
            f"velocity_input: {velocity_input.get_name()!r} is on {owner.get_name()!r}, a system not in this builder"
        )
    unknown = [m for m in validity_ports if m not in modality_ports]
    if unknown:
        raise ConfigError(f"validity_ports: {unknown} are not modalities; the modalities are {list(modality_ports)}")
    for m, port in validity_ports.items():
        if port.size() != 1:
            raise ConfigError(f"validity_ports[{m!r}]: expected a 1-vector (1 = valid), got a {port.size()}-vector")
    unknown = [m for m in references if m not in rows]
    if unknown:
        raise ConfigError(f"references: {unknown} are not imitated; the imitated rows are {list(rows)}")
    if dataset is not None:
        for m in rows:
            port = modality_ports.get(m)
            if port is not None and m in dataset.blocks and port.size() != dataset.blocks[m].shape[0]:
                raise ConfigError(
                    f"modality_ports[{m!r}]: expected a {dataset.blocks[m].shape[0]}-vector (the dataset's {m} rows), "
                    f"got a {port.size()}-vector"
                )
        if velocity_input.size() != dataset.J:
            raise ConfigError(
                f"velocity_input: expected a {dataset.J}-vector (one velocity per joint of the dataset), "
                f"got a {velocity_input.size()}-vector"
            )
    if velocity_range is not None:
        J = velocity_input.size()
        shapes = [np.shape(np.asarray(v, float)) for v in velocity_range]
        if len(shapes) != 2 or any(shape != (J,) for shape in shapes) or np.any(np.greater(*velocity_range)):
            raise ConfigError(
                f"velocity_range: expected (vmin, vmax), {J} values each in rad/s with vmin <= vmax, "
                f"got shapes {shapes}"
            )
    if "hearing" in extra_inputs and extra_inputs["hearing"].size() != len(keys):
        raise ConfigError(
            f"extra_inputs['hearing']: expected a {len(keys)}-vector (one value per key, {keys[0]}..{keys[-1]}: "
            f"the notes sounding), got a {extra_inputs['hearing'].size()}-vector"
        )


def demonstration_pace(demonstration: Demonstration, dataset: SensorimotorDataset) -> TeacherPace:
    """How the teacher played (:func:`~drake_mmimit.imitation.servo.teacher_pace`), from the
    demonstration's fingertip, in the dataset's units."""
    if demonstration.fingertip is None or demonstration.fingertip_depth is None:
        raise DatasetError("fingertip: the servo follows the teacher's fingertip and its depth (record them)")
    image, depth = dataset.normalisation.get("fingertip", {}), dataset.normalisation.get("fingertip_depth", {})
    if "width" not in image or "near" not in depth:
        raise DatasetError("normalisation: expected the fingertip's image size and depth range (babble again)")
    return teacher_pace(
        demonstration.times,
        demonstration.fingertip,
        demonstration.fingertip_depth,
        demonstration.touch,
        (float(image["width"]), float(image["height"])),
        1000.0 * (float(depth["far"]) - float(depth["near"])),
        demonstration.fingertip_valid,
    )


def teacher_piece(demonstration: Demonstration) -> TeacherPiece:
    """How the teacher played ``demonstration``: as it recorded it
    (:attr:`~drake_mmimit.imitation.demonstration.Demonstration.teacher`), or, for one that
    records none (a video's, an older file's), the default teacher's playing of the notes it
    heard (a beat each, at its tempo: its moves between them set the teacher's speeds)."""
    if demonstration.teacher is not None:
        return demonstration.teacher
    keys = list(demonstration.notes) or DemonstrationConfig().keys
    return TeacherPiece.of(DemonstrationConfig(), keys=keys, tempo_bpm=demonstration.tempo_bpm)


def _press_s(teacher: TeacherPiece, demonstration: Demonstration) -> float:
    """The teacher's press time (s): its ``tempo_press_beats`` of a beat at the piece's fastest."""
    return teacher.tempo_press_beats * 60.0 / demonstration.fastest_tempo_bpm


def press_at_tempo(settings: ImitationConfig, demonstration: Demonstration) -> ImitationConfig:
    """The learned press at a tempo: its approach, descent and lift at the teacher's own
    pace (its finger's stroke in its press time, :func:`teacher_piece`: 123 mm/s at 60 beats a
    minute, at most the press's bound of 200), not the slow task's 40, 15 and 25 mm/s, which
    press too late at a tempo (docs/decisions.md); a copy of ``settings``. What
    :func:`AddImitation` plays the range search's press at for a demonstration at a tempo."""
    d = teacher_piece(demonstration)
    pace_mm_s = 1000.0 * (d.tempo_clearance_m + d.tempo_press_depth_m) / _press_s(d, demonstration)
    out = copy.deepcopy(settings)
    press = out.search.press
    press.approach_mm_s = max(press.approach_mm_s, min(pace_mm_s, 200.0))
    press.descent_mm_s = max(press.descent_mm_s, min(pace_mm_s, 200.0))
    press.lift_mm_s = max(press.lift_mm_s, min(pace_mm_s, 200.0))
    return out


def baseline_heights(demonstration: Demonstration, period: float) -> dict[str, float]:
    """The model-based baseline's pad heights, speeds and gain (a model-based user picks the
    ones the task needs, as the teacher's path does), the keyword arguments of a
    :class:`~drake_mmimit.imitation.diffik.DiffIKImitationController` ticking every ``period``
    s: none for the slow task (its defaults: 25 mm above the keys, 3 cm/s down, 8 cm/s at
    most, the error closed in a period); at a tempo (the demonstration's ``tempo_bpm``) the
    teacher's own (:func:`teacher_piece`): its finger ``tempo_clearance_m`` above the keys,
    coming down in its press time (a ``tempo_press_beats`` of a beat), as fast as the teacher's
    finger moves at its fastest, the servo at
    :data:`~drake_mmimit.imitation.diffik.TEMPO_GAIN_PER_S` (at most one a period), the pad
    aimed :data:`~drake_mmimit.imitation.diffik.TEMPO_PRESS_DEPTH_M` into the key, its visual
    lead bounded by the teacher's move between keys (``tempo_move_beats`` of a beat)."""
    if demonstration.tempo_bpm <= 0:
        return {}
    d = teacher_piece(demonstration)
    return {
        "clearance_m": d.tempo_clearance_m,
        "max_descent_m_s": (d.tempo_clearance_m + d.tempo_press_depth_m) / _press_s(d, demonstration),
        "max_speed_m_s": min(2.0, max(MAX_PAD_SPEED_M_S, *teacher_speeds(d).values())),
        "gain_per_s": min(TEMPO_GAIN_PER_S, 1.0 / period),
        "press_depth_m": TEMPO_PRESS_DEPTH_M,
        "move_s": teacher_move_s(demonstration),
    }


def teacher_move_s(demonstration: Demonstration) -> float | None:
    """The teacher's move between keys at the demonstration's tempo (s: ``tempo_move_beats`` of
    a beat at its fastest tempo, :func:`teacher_piece`); None in the slow task."""
    if demonstration.tempo_bpm <= 0:
        return None
    return teacher_piece(demonstration).tempo_move_beats * 60.0 / demonstration.fastest_tempo_bpm


def _range_search(dataset, rows, held, settings, validity_ports, extra_inputs, velocity_range, seed, demonstration):
    """The range search over ``dataset`` (paper II-B) in the controller's slot: with the solver
    "servo", the baseline's law on it, paced by the ``demonstration`` it plays."""
    if settings.search.press.mode == "phase" and "hearing" not in extra_inputs:
        raise ConfigError("extra_inputs: expected 'hearing' (the notes the robot hears) for press.mode 'phase'")
    if settings.search.solve.solver == "servo":
        if settings.learning.enabled:
            raise ConfigError("learning.enabled: the servo learns nothing while playing (expected false)")
        return LearnedServoController(
            dataset,
            settings.search,
            demonstration_pace(demonstration, dataset),
            period=settings.period,
            send_period=settings.send_period,
            start=settings.start_s,
            held=held,
            hearing_size=extra_inputs["hearing"].size(),
            validity=[m for m in validity_ports if m in rows and m in ("fingertip", "fingertip_depth")],
            move_s=teacher_move_s(demonstration),
        )
    return RangeSearchImitationController(
        dataset,
        rows,
        settings.search,
        period=settings.period,
        send_period=settings.send_period,
        start=settings.start_s,
        validity=[m for m in validity_ports if m in rows],
        learning=settings.learning,
        velocity_range=velocity_range,
        held=held,
        seed=seed,
        hearing_size=extra_inputs["hearing"].size() if "hearing" in extra_inputs else 1,
        deaf=settings.deaf,
    )


def _log(builder, controller, modality_ports, validity_ports, teacher, inference, settings, log_ports, prefix):
    """The log at the control period: every sensed modality, its validity, every reference (the
    teacher's, at its own time), the range search's counts and the inferred touch."""
    ports = {**dict(modality_ports), **{f"{m}_valid": p for m, p in validity_ports.items()}}
    ports |= {f"{m}_reference": p for m, p in teacher.items()}
    if isinstance(controller, LEARNED_CONTROLLERS):
        ports["neighbours"] = controller.GetOutputPort("num_neighbours")
        ports["press_phase"] = controller.GetOutputPort("press_phase")
        if settings.learning.enabled:
            ports["learned_columns"] = controller.GetOutputPort("learned_columns")
            ports["learning_ticks"] = controller.GetOutputPort("learning_ticks")
    if inference is not None:
        ports["touch_inferred"] = inference.GetOutputPort("touch_inferred")
    ports |= dict(log_ports or {})
    return PortLog(builder, prefixed(prefix, "imitation_log"), ports, settings.period)


def _check_in_builder(builder, settings, rows, ports: _Ports) -> None:
    """A port for each imitated modality (a dead skin needs no touch port: the controller reads
    zero or the inferred touch), and every port named and the timestamp input on a system of
    this builder, checked before anything is added to it."""
    missing = [m for m in rows if m not in ports.modality and not (m == "touch" and settings.dead_skin)]
    if missing:
        raise ConfigError(
            f"modality_ports: expected a port for each imitated modality, missing {missing} "
            f"(given {list(ports.modality)})"
        )
    for field, named in ports.named().items():
        check_ports_in_builder(builder, field, named)
    timestamp = ports.timestamp
    if timestamp is not None and not in_builder(builder, timestamp.get_system()):
        raise ConfigError(
            f"timestamp_input: {timestamp.get_name()!r} is on {timestamp.get_system().get_name()!r}, "
            "a system not in this builder"
        )


def _check_extra_inputs(controller: LeafSystem, extra_inputs: Mapping[str, OutputPort]) -> None:
    """Every extra input is an input of the controller (refused before anything is added)."""
    inputs = [controller.get_input_port(k).get_name() for k in range(controller.num_input_ports())]
    unused = [name for name in extra_inputs if name not in inputs]
    if unused:
        raise ConfigError(f"extra_inputs: {unused} are not inputs of the controller; its inputs are {inputs}")


def _eye_log(blind: BlindEye | None, eye_ports, eye_valid) -> dict[str, OutputPort]:
    """With a blind eye, what to log beside the rest: when it was blind, and what the eye
    rendered beside what was inferred."""
    if blind is None:
        return {}
    logged = {"blind": blind.GetOutputPort("blind")}
    for m in IMAGE_FROM_POSTURE.targets:
        if m in eye_ports:
            logged[f"{m}_eye"] = eye_ports[m]
            logged[f"{m}_inferred"] = blind.GetOutputPort(f"{m}_inferred")
            if m in eye_valid:
                logged[f"{m}_eye_valid"] = eye_valid[m]
    return logged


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
    references: Mapping[str, OutputPort] | None = None,
    keys: Sequence[str] = NOTE_NAMES,
    prefix: str = "",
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
    ``lookahead`` (:class:`~drake_mmimit.imitation.timing.Lookahead`): the controller reads
    its references that far ahead; by default as ``settings.lookahead`` says
    (:func:`imitation_lookahead`: "learned", one period plus the lag learned from ``dataset``;
    "off", none: the paper's playback). ``references``: one's own reference source for a
    modality (modality -> OutputPort of its size) in place of the demonstration's (it is read
    as it is, with no lookahead, and logged as that modality's reference). ``keys``: the names of
    the ``hearing`` port's entries (the octave's by default). ``prefix`` names every system added
    (``"<prefix>.imitation_controller"``, ...), so that two rigs build in one diagram.
    """
    check_prefix(prefix)
    given = (modality_ports, validity_ports, extra_inputs, references, log_ports)
    ports = _Ports(*(dict(p or {}) for p in given), velocity_input, timestamp_input)
    if controller is None and dataset is None:
        raise DatasetError("dataset: the range-search controller needs one (babble first)")
    names = list(joint_names if joint_names is not None else dataset.joint_names if dataset is not None else [])
    settings.validate("settings.", joint_names=names)  # as given, before the tuning raises any pace
    if controller is None and settings.search.press.mode == "phase" and demonstration.tempo_bpm > 0:
        settings = press_at_tempo(settings, demonstration)  # the range search's press at the teacher's pace
    rows, held = imitated_rows(settings, names)
    _check_in_builder(builder, settings, rows, ports)
    _check_ports(lambda system: in_builder(builder, system), dataset, rows, ports, list(keys), velocity_range)
    if "proprioception" in rows and "proprioception" not in ports.own:
        start_proprioception = check_start_proprioception(start_proprioception, names)
    if controller is None:
        controller = _range_search(
            dataset, rows, held, settings, ports.validity, ports.extra, velocity_range, seed, demonstration
        )
    _check_extra_inputs(controller, ports.extra)
    if lookahead is None:
        lookahead = imitation_lookahead(settings, dataset, controller)
    return _add_imitation(
        builder,
        dataset,
        demonstration,
        settings,
        rows,
        held,
        start_proprioception,
        controller,
        lookahead,
        ports,
        prefix,
    )


def _add_imitation(
    builder, dataset, demonstration, settings, rows, held, start_proprioception, controller, lookahead, ports, prefix
) -> Imitation:
    """What :func:`AddImitation` adds once every input is checked: the faults, the references,
    the touch source, the controller in its slots and the log."""
    start, own, extra_inputs = settings.start_s, ports.own, ports.extra
    # Faults: a blind eye (the fingertip inferred from proprioception around each
    # press) and deafness (nothing heard).
    modality_ports, validity_ports, blind = _blind_eye(
        builder, dataset, settings, demonstration, ports.modality, ports.validity, start, prefix
    )
    if settings.deaf and "hearing" in extra_inputs:
        silence = ConstantVectorSource(np.zeros(extra_inputs["hearing"].size()))
        extra_inputs["hearing"] = add_named(builder, prefixed(prefix, "deaf"), silence).get_output_port()
    demonstrated = {m: r for m, r in rows.items() if m not in own}
    references = (demonstration, demonstrated, held, start, start_proprioception)
    sources = _references(builder, *references, lookahead, prefix=prefix)
    read = {m: s.get_output_port() for m, s in sources.items()} | own
    touch, inference = (
        _touch_source(builder, dataset, settings, modality_ports, start, prefix) if "touch" in rows else (None, None)
    )
    add_named(builder, prefixed(prefix, "imitation_controller"), controller)
    _connect_slots(builder, controller, modality_ports, validity_ports, read, extra_inputs, touch)
    builder.Connect(controller.GetOutputPort("velocity"), ports.velocity)
    if ports.timestamp is not None:
        builder.Connect(controller.GetOutputPort("command_timestamp"), ports.timestamp)
    # The log keeps the teacher's references at their own time (what the errors and figures
    # compare with); a controller reading ahead reads its own, shifted sources.
    teacher = read
    if lookahead != Lookahead():
        at_own_time = _references(builder, *references, Lookahead(), "teacher", prefix)
        teacher = {m: s.get_output_port() for m, s in at_own_time.items()} | own
    logged = _eye_log(blind, ports.modality, ports.validity) | ports.log
    log = _log(builder, controller, modality_ports, validity_ports, teacher, inference, settings, logged, prefix)
    return Imitation(
        controller=controller,
        references=sources,
        rows=rows,
        held=held,
        start=start,
        period=settings.period,
        duration=demonstration.duration,
        log=log,
        inference=inference,
        touch_dead=settings.dead_skin and "touch" in rows,
        blind_eye=blind,
        lookahead=lookahead,
        settings=settings,
    )
