"""Shared test scaffolding: a station with scripted commands, and loggers."""

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit import icub_constants as K
from drake_mmimit.model_writer import key_layout
from drake_mmimit.scripted import pad_velocity_to_joint_velocity, pose_with_pad_at
from drake_mmimit.station import MakeStation, X_WKeyboard


def press_plan(scenario, note: str, down: float = 0.025, t_down: float = 0.4, t_hold: float = 0.2):
    """A start pose with the pad 1 cm above ``note`` and a command pressing it ``down`` m."""
    key = next(k for k in key_layout() if k["name"] == note)
    x = key["x"] if key["black"] else -0.03
    top = K.BLACK_KEY_RISE if key["black"] else 0.0
    above = X_WKeyboard(scenario).multiply([x, key["y"], top + 0.01])
    q0 = pose_with_pad_at(above, np.deg2rad(scenario.arm.home_deg))
    v = pad_velocity_to_joint_velocity(q0, [0, 0, -down / t_down])
    t1, t2, t3 = t_down, t_down + t_hold, 2 * t_down + t_hold
    command = TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold([0, t1, t2, t3, t3 + 1.0], np.column_stack([v, 0 * v, -v, 0 * v, 0 * v]))
    )
    return q0, command


def add_station(builder, scenario):
    return builder.AddNamedSystem("station", MakeStation(scenario))


def set_arm_start(simulator, station, q0):
    plant = station.GetSubsystemByName("plant")
    plant.SetPositions(
        plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), plant.GetModelInstanceByName("icub"), q0
    )
