"""The exploration phase's settings (paper section II-A and III)."""

from dataclasses import dataclass, field


@dataclass
class ExplorationConfig:
    """Babbling: primitive duration d, per-joint velocity ranges and timing.

    ``vmin_deg_s``/``vmax_deg_s``: the "biased uniform distributions, bounded by safe
    minimum and maximum velocities" of section III, per arm joint in deg/s. Our defaults:
    at most 10 deg/s (the public iCub babbling module caps at 20), biased so that the first
    half-stroke more often lowers the hand (shoulder pitch and yaw, wrist pitch positive)
    and some primitives reach the keys 3 cm below the home pose; every primitive returns.
    ``start``: the first t0, after the tracker has locked on to the hand.
    """

    duration: float = 2.0
    vmin_deg_s: list[float] = field(default_factory=lambda: [-5.0, -6.0, -5.0, -6.0, -8.0, -6.0, -8.0])
    vmax_deg_s: list[float] = field(default_factory=lambda: [10.0, 6.0, 8.0, 6.0, 8.0, 10.0, 8.0])
    start: float = 0.2
    send_period: float = 0.05
