"""KeyboardMonitor and pressing keys in the station (issue #2, item 4)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit import icub_constants as K
from drake_mmimit.keyboard import KeyboardMonitor, notes_played
from drake_mmimit.model_writer import NOTE_NAMES, key_layout
from drake_mmimit.scripted import pad_velocity_to_joint_velocity, pose_with_pad_at
from drake_mmimit.station import MakeStation, Scenario, X_WKeyboard


def test_dut_sounds_past_70_percent_and_releases_with_hysteresis():
    dut = KeyboardMonitor(["A", "B"], dip=0.01, sound_fraction=0.7, release_fraction=0.6, period=0.01)
    # Key A goes down to 8 mm then back up; key B only reaches 6.5 mm.
    t = [0.0, 0.1, 0.2, 0.3]
    qa = [0.0, -0.008, -0.0065, 0.0]
    qb = [0.0, -0.0065, -0.0065, 0.0]
    source = TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, np.array([qa, qb, [0] * 4, [0] * 4])))
    builder = DiagramBuilder()
    builder.AddSystem(source)
    builder.AddSystem(dut)
    builder.Connect(source.get_output_port(), dut.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.2)
    context = dut.GetMyContextFromRoot(simulator.get_context())
    assert list(dut.GetOutputPort("notes_sounding").Eval(context)) == [1.0, 0.0]  # 6.5 mm > 6 mm: still on
    simulator.AdvanceTo(0.3)
    events = dut.GetOutputPort("note_events").Eval(context)
    assert [(e.note, e.on) for e in events] == [("A", True), ("A", False)]
    assert 0.08 < events[0].time < 0.1 and 0.2 < events[1].time < 0.3


def _key(name):
    return next(k for k in key_layout() if k["name"] == name)


@pytest.mark.parametrize("note", ["E4", "A#4"])
def test_pressing_a_key_with_a_fingertip_sounds_that_note_only(note):
    scenario = Scenario()
    key = _key(note)
    x_front = -0.03 if not key["black"] else key["x"]  # press the front of a white key
    top = K.BLACK_KEY_RISE if key["black"] else 0.0
    above = X_WKeyboard(scenario).multiply([x_front, key["y"], top + 0.01])
    q0 = pose_with_pad_at(above, np.deg2rad(scenario.arm.home_deg))
    v = pad_velocity_to_joint_velocity(q0, [0, 0, -0.025 / 0.4])  # 2.5 cm down in 0.4 s
    command = TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold([0, 0.4, 0.6, 1.0, 1.4], np.column_stack([v, 0 * v, -v, 0 * v, 0 * v]))
    )
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStation(scenario))
    builder.AddSystem(command)
    builder.Connect(command.get_output_port(), station.GetInputPort("icub.velocity_commanded"))
    simulator = Simulator(builder.Build())
    context = station.GetMyContextFromRoot(simulator.get_mutable_context())
    plant = station.GetSubsystemByName("plant")
    plant.SetPositions(
        plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), plant.GetModelInstanceByName("icub"), q0
    )
    simulator.Initialize()
    simulator.AdvanceTo(0.55)
    sounding = station.GetOutputPort("keyboard.notes_sounding").Eval(context)
    assert [NOTE_NAMES[i] for i in np.flatnonzero(sounding)] == [note]
    simulator.AdvanceTo(1.4)
    events = station.GetOutputPort("keyboard.note_events").Eval(context)
    assert [(e.note, e.on) for e in events] == [(note, True), (note, False)]
    assert notes_played(events) == [note]
