"""KeyboardMonitor and pressing keys in the station (issue #2, item 4)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit.keyboard import KeyboardMonitor, notes_played, press_attribution
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.logs import PortLog
from drake_mmimit.scenario import Scenario
from drake_mmimit.score import spans_from_events
from drake_mmimit.scripted import press_plan
from helpers import add_station, set_arm_start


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


def test_dut_counts_the_events_its_log_has_no_room_for():
    dut = KeyboardMonitor(["A"], dip=0.01, period=0.01, capacity=1)
    source = TrajectorySource(PiecewisePolynomial.FirstOrderHold([0, 0.1, 0.2], np.array([[0, -0.009, 0], [0, 0, 0]])))
    builder = DiagramBuilder()
    builder.AddSystem(source)
    builder.AddSystem(dut)
    builder.Connect(source.get_output_port(), dut.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    context = dut.GetMyContextFromRoot(simulator.get_context())
    assert [(e.note, e.on) for e in dut.note_events(context)] == [("A", True)]
    assert dut.dropped_events(context) == 1


@pytest.mark.slow
@pytest.mark.parametrize("note", ["E4", "A#4"])
def test_pressing_a_key_with_a_fingertip_sounds_that_note_only(note):
    scenario = Scenario()
    q0, command = press_plan(scenario, note)  # 1 cm above the key, 2.5 cm down in 0.4 s, held 0.2 s
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    builder.AddSystem(command)
    builder.Connect(command.get_output_port(), station.GetInputPort("icub.velocity"))
    simulator = Simulator(builder.Build())
    context = station.GetMyContextFromRoot(simulator.get_mutable_context())
    set_arm_start(simulator, station, q0)
    simulator.Initialize()
    simulator.AdvanceTo(0.55)
    sounding = station.GetOutputPort("keyboard.notes_sounding").Eval(context)
    assert [NOTE_NAMES[i] for i in np.flatnonzero(sounding)] == [note]
    simulator.AdvanceTo(1.6)
    events = station.GetOutputPort("keyboard.note_events").Eval(context)
    assert [(e.note, e.on) for e in events] == [(note, True), (note, False)]
    assert notes_played(events) == [note]


@pytest.mark.slow
def test_the_station_says_which_geometry_pressed_a_key_and_how_hard():
    """Issue "Play the piece", item 2: the fingertip pressing E4 is named, with its peak force."""
    scenario = Scenario()
    q0, command = press_plan(scenario, "E4")
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    builder.AddSystem(command)
    builder.Connect(command.get_output_port(), station.GetInputPort("icub.velocity"))
    log = PortLog(builder, "forces", {"forces": station.GetOutputPort("keyboard.press_forces")}, 0.01)
    simulator = Simulator(builder.Build())
    context = station.GetMyContextFromRoot(simulator.get_mutable_context())
    set_arm_start(simulator, station, q0)
    simulator.Initialize()
    simulator.AdvanceTo(1.6)
    dut = station.GetSubsystemByName("keyboard.press_forces")
    logged = log.read(simulator.get_context())
    spans = spans_from_events(station.GetOutputPort("keyboard.note_events").Eval(context), t_end=1.6)
    who = press_attribution(
        logged["time"], logged["forces"], dut.presser_names, NOTE_NAMES, spans, playing="icub::middle_tip_collision"
    )
    assert [n["key"] for n in who["notes"]] == ["E4"]
    assert who["notes"][0]["presser"] == "icub::middle_tip_collision"
    assert 0.7 < who["notes"][0]["peak_force_n"] < 100.0  # at least what a key needs to sound
    assert who["peak_press_force_n"] == who["notes"][0]["peak_force_n"]
    # Nothing but the playing fingertip touched the keyboard in this press.
    assert who["largest_other_force_n"] < 0.05, who
    forces = logged["forces"]
    assert forces.shape[1] == 2 * (len(NOTE_NAMES) + 1) + 2 and forces[:, 2 * NOTE_NAMES.index("E4")].max() > 0.7
