"""LearnedServoController in a closed loop with a known linear arm: the fingertip's image point
and depth are a fixed matrix of the joint angles, babbled, then servoed to a reference."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, Integrator, MatrixGain

from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.servo import FOLLOW, TeacherPace
from drake_mmimit.imitation.servo_controller import LearnedServoController
from drake_mmimit.settings import Variant

J = 7
#: The arm: the fingertip's (x, y, depth), normalised, as a linear function of the joint angles (rad).
M = np.array(
    [
        [0.10, -0.05, 0.15, 0.00, 0.05, 0.00, 0.02],
        [0.00, 0.10, -0.05, 0.05, 0.00, 0.05, 0.00],
        [0.05, 0.00, 0.00, 0.10, 0.00, -0.05, 0.05],
    ]
)
OFFSET = np.array([0.5, 0.5, 0.5])
LOWER, UPPER = -np.ones(J), np.ones(J)
PACE = TeacherPace(lateral_px_s=60.0, depth_mm_s=100.0, descent_mm=15.0)


def _dataset(n=80, duration=1.0):
    rng = np.random.default_rng(4)
    A = rng.uniform(-0.2, 0.2, (J, n))
    q0 = rng.uniform(-0.3, 0.3, (J, n))
    change = M @ A * (duration / 2)  # each half-stroke's change of the fingertip
    starts = (q0 - LOWER[:, None]) / (UPPER - LOWER)[:, None]
    blocks = {
        "proprioception": A * (duration / 2) / (UPPER - LOWER)[:, None],
        "fingertip": change[:2],
        "fingertip_depth": change[2:],
        "touch": np.zeros((1, n)),
    }
    start_blocks = {
        "proprioception": starts,
        "fingertip": (M @ q0)[:2] + OFFSET[:2, None],
        "fingertip_depth": (M @ q0)[2:] + OFFSET[2],
        "touch": np.zeros((1, n)),
    }
    return SensorimotorDataset(
        blocks=blocks,
        A=A,
        joint_names=[f"j{k}" for k in range(J)],
        joint_lower=LOWER,
        joint_upper=UPPER,
        duration=duration,
        normalisation={"fingertip": {"width": 320, "height": 240}, "fingertip_depth": {"near": 0.2, "far": 0.6}},
        start_blocks=start_blocks,
    )


def _loop(reference, seconds=3.0):
    builder = DiagramBuilder()
    arm = builder.AddSystem(Integrator(J))  # q' = v
    dut = builder.AddSystem(
        LearnedServoController(
            _dataset(), Variant("learned_servo").search, PACE, period=0.05, send_period=0.05, start=0.0, held=[2]
        )
    )
    fingertip = builder.AddSystem(MatrixGain(M))
    offset = builder.AddSystem(ConstantVectorSource(OFFSET))
    add = builder.AddSystem(Adder(2, 3))
    split = builder.AddSystem(Demultiplexer([2, 1]))
    posture = builder.AddSystem(MatrixGain(np.diag(1 / (UPPER - LOWER))))
    half = builder.AddSystem(ConstantVectorSource(-LOWER / (UPPER - LOWER)))
    normalised = builder.AddSystem(Adder(2, J))
    builder.Connect(arm.get_output_port(), fingertip.get_input_port())
    builder.Connect(fingertip.get_output_port(), add.get_input_port(0))
    builder.Connect(offset.get_output_port(), add.get_input_port(1))
    builder.Connect(add.get_output_port(), split.get_input_port())
    builder.Connect(arm.get_output_port(), posture.get_input_port())
    builder.Connect(posture.get_output_port(), normalised.get_input_port(0))
    builder.Connect(half.get_output_port(), normalised.get_input_port(1))
    builder.Connect(normalised.get_output_port(), dut.GetInputPort("proprioception"))
    builder.Connect(split.get_output_port(0), dut.GetInputPort("fingertip"))
    builder.Connect(split.get_output_port(1), dut.GetInputPort("fingertip_depth"))
    for name, value in (
        ("fingertip_reference", reference[:2]),
        ("fingertip_depth_reference", reference[2:]),
        ("fingertip_valid", [1.0]),
        ("touch", [0.0]),
        ("touch_reference", [0.0]),
        ("hearing", [0.0]),
    ):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(), dut.GetInputPort(name))
    builder.Connect(dut.GetOutputPort("velocity"), arm.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(seconds)
    root = simulator.get_context()
    seen = add.get_output_port().Eval(add.GetMyContextFromRoot(root))
    return dut, dut.GetMyContextFromRoot(root), seen, arm.get_output_port().Eval(arm.GetMyContextFromRoot(root))


def test_dut_servos_the_fingertip_to_its_reference_with_the_held_joint_still():
    reference = OFFSET + np.array([0.02, -0.015, 0.01])
    dut, context, fingertip, q = _loop(reference)
    np.testing.assert_allclose(fingertip[:2] * [320, 240], reference[:2] * [320, 240], atol=0.5)  # within 0.5 px
    assert abs(fingertip[2] - reference[2]) * 400 < 0.5  # within 0.5 mm of depth
    assert q[2] == 0.0  # the held joint never moved
    assert dut.GetOutputPort("press_phase").Eval(context)[0] == FOLLOW
    assert dut.GetOutputPort("num_neighbours").Eval(context)[0] == 20
    assert dut.GetOutputPort("void_searches").Eval(context)[0] == 0
    assert abs(dut.GetOutputPort("command_timestamp").Eval(context)[0] - 3.0) <= 0.05 + 1e-9


def test_two_runs_of_the_same_loop_are_the_same_bit_for_bit():
    reference = OFFSET + np.array([0.01, 0.01, -0.01])
    assert np.array_equal(_loop(reference, 1.0)[3], _loop(reference, 1.0)[3])


@pytest.mark.parametrize("size", [0, 2.5])
def test_hearing_of_no_key_or_part_of_one_is_refused_in_one_line_by_both_learned_controllers(size):
    from drake_mmimit.errors import ConfigError
    from drake_mmimit.imitation.controller import RangeSearchImitationController

    rows = {"proprioception": [2], "fingertip": None, "fingertip_depth": None, "touch": None}
    makers = [
        lambda: LearnedServoController(
            _dataset(),
            Variant("learned_servo").search,
            PACE,
            period=0.05,
            send_period=0.05,
            start=0.0,
            held=[2],
            hearing_size=size,
        ),  # fmt: skip
        lambda: RangeSearchImitationController(_dataset(), rows, Variant("learned_press").search, hearing_size=size),
    ]
    for make in makers:
        with pytest.raises(ConfigError, match=r"^hearing_size: expected a whole number >= 1 \(one per key\)") as e:
            make()
        assert len(str(e.value).splitlines()) == 1


def test_at_a_tempo_the_servo_reads_its_visual_references_ahead_by_its_lag_within_half_the_teachers_move():
    from drake_mmimit.errors import ConfigError

    def make(move_s, period=0.05, visual_lead="lag"):
        search = Variant("learned_servo").search
        search.servo.visual_lead = visual_lead
        return LearnedServoController(
            _dataset(), search, PACE, period=period, send_period=period, start=0.0, held=[2], move_s=move_s
        )

    assert make(None).lateral_lead_s() == 0.0  # the slow task: at their own time
    assert make(0.35).lateral_lead_s() == pytest.approx(0.1)  # 60 beats a minute: its 10/s loop's lag
    assert make(0.175, 0.04).lateral_lead_s() == pytest.approx(0.0875)  # 120: half the teacher's 0.175 s move
    assert make(0.35, visual_lead="none").lateral_lead_s() == 0.0  # asked for none
    with pytest.raises(ConfigError, match=r"visual_lead: expected one of \['none', 'lag'\], got 'far'"):
        make(0.35, visual_lead="far")
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ConfigError, match=r"^move_s: expected the teacher's move between keys in s \(> 0\)"):
            make(bad)
