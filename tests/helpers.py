"""Shared test scaffolding: a station in a builder, and the arm's start pose."""

from drake_mmimit.station import MakeStation


def add_station(builder, scenario):
    return builder.AddNamedSystem("station", MakeStation(scenario))


def set_arm_start(simulator, station, q0):
    plant = station.GetSubsystemByName("plant")
    plant.SetPositions(
        plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), plant.GetModelInstanceByName("icub"), q0
    )
