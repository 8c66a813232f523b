"""The model-based baseline: what a Drake user with a known model of the robot,
the camera and the keyboard would do in place of the paper's learned representation.

The visual reference (the teacher hand's tracked centre) is back-projected through the
camera model onto the height where the robot's hand centre must be (the playing pad above
the keys while the touch reference is 0, pressed into them while it is 1), after moving it
by the tracker's offset from the model (the model's projection of the robot's hand centre
less its tracked centre, so that the tracker's bias, the same for both hands, cancels).
Less the hand's centre-to-pad offset, that is the pad's target, and Drake's
``DoDifferentialInverseKinematics`` turns the pad's wanted velocity, with the plant's
translational Jacobian, into joint velocities
under the arm's velocity and position limits, the held joints' velocity bounds set to zero
(the paper's faulty joint) and a pull to the home posture in the null space. While the
tracker has no hand the arm holds still. The paper claims its method needs less
computation than IK (section I); ``benchmarks/`` measures both.

Aimed with the fingertip's marker (``visual="fingertip"``) the same computation
uses the marker's point on the playing fingertip in place of the hand's centre, on the
teacher's hand and the robot's, and presses 8.5 mm deep (past the sounding point, short of
the stop); the pad descends at most 0.03 m/s. That is the fair model-based rival of the
learned controller: it sees what the learned one sees. Its timing (the references read ahead, a press begun
its descent time early and aimed where the teacher pressed) is
:mod:`drake_mmimit.imitation.timing`'s. Following the teacher's fingertip in depth as well
stalled short of sounding or struck twice on some pairs, and was taken out (docs/decisions.md).

At a tempo the keys' height is the key's under the target: over a black key's footprint the pad hovers
and presses the key's rise higher (aimed at the white keys' height it hovered a few mm above
the black key and pressed it into its stop, notes struck twice or early). At a tempo its
visual references are read ahead by its press lead as well between presses
(:meth:`DiffIKPlanner.lateral_lead_s`), so that its pad is over the key when its descent begins.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError
from drake_mmimit.geometry import X_WEye, X_WKeyboard, intrinsics
from drake_mmimit.imitation.timing import lateral_lead_s
from drake_mmimit.layout import fingertip_marker_point, hand_centre, key_layout
from drake_mmimit.plumbing import ARM_URL, ConfigureParser
from drake_mmimit.scenario import Scenario
from drake_mmimit.scripted import pad_point_in_hand

#: Our choices for the baseline (the teacher's path used the same heights: a model-based
#: user picks the ones the task needs): the pad's height above the key tops while the touch
#: reference is 0, and below them (into the key, which stops at its 10 mm dip) while it is
#: 1; the fastest the pad is asked to move; the servo gain (1: close the error in one
#: control period); the null-space pull to the home posture.
CLEARANCE_M = 0.025
PRESS_DEPTH_M = 0.012
#: Aimed at the fingertip's marker, the pad presses 8.5 mm into the key: past its sounding
#: point (7 mm of the 10 mm dip), short of its stop, so the press cannot wind up against it
#: (12 mm, into the stop, pressed with 10-12 N; 8.5 mm with under 2 N).
FINGERTIP_PRESS_DEPTH_M = 0.0085
#: The visual quantity the baseline aims with -> the point of the hand it stands for.
AIM_POINTS = {"vision": hand_centre, "fingertip": fingertip_marker_point}
MAX_PAD_SPEED_M_S = 0.08
#: The fastest the pad is asked to move down: a press is its own, slower motion (at 0.08 m/s
#: the fingertip struck the key ten times harder for a moment than it then rested on it; at
#: 0.03 m/s down the peak stays near the held force).
MAX_DESCENT_M_S = 0.03
GAIN = 1.0
#: At a tempo the gain per second (1/s) in place of one period's: 10/s, at most one a period.
#: Half of it presses late (its pad still coming down), twice it (one a period) overshoots
#: into the key's stop and bounces back past its release (docs/decisions.md).
TEMPO_GAIN_PER_S = 10.0
#: At a tempo, the fingertip's pad aims 9.5 mm into the key (short of its 10 mm stop): with the
#: teacher's press time to get there, at 8.5 mm it stalled short of sounding on some keys
#: (docs/decisions.md).
TEMPO_PRESS_DEPTH_M = 0.0095
POSTURE_GAIN = 0.5


def _arm_plant() -> MultibodyPlant:
    plant = MultibodyPlant(0.0)
    parser = ConfigureParser(Parser(plant))
    parser.AddModels(url=ARM_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("chest"), RigidTransform())
    plant.Finalize()
    return plant


class DiffIKPlanner:
    """The baseline's computation, one tick at a time (no Drake system: benchmarks call it
    directly): the pad target from the references, then one DiffIK solve."""

    def __init__(
        self,
        scenario: Scenario,
        period: float,
        constrained: list[int],
        aim: str = "vision",
        clearance_m: float = CLEARANCE_M,
        max_descent_m_s: float = MAX_DESCENT_M_S,
        max_speed_m_s: float = MAX_PAD_SPEED_M_S,
        gain_per_s: float | None = None,
        press_depth_m: float | None = None,
        move_s: float | None = None,
    ):
        if aim not in AIM_POINTS:
            raise ConfigError(f"aim: expected one of {list(AIM_POINTS)}, got {aim!r}")
        for name, value in (("clearance_m", clearance_m), ("max_descent_m_s", max_descent_m_s)):
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"{name}: expected a number > 0, got {value!r}")
        if not (np.isfinite(max_speed_m_s) and 0 < max_speed_m_s <= 2.0):
            raise ConfigError(f"max_speed_m_s: expected a speed in (0, 2] m/s, got {max_speed_m_s!r}")
        if press_depth_m is not None and not (np.isfinite(press_depth_m) and 0 < press_depth_m < K.KEY_DIP):
            raise ConfigError(
                f"press_depth_m: expected in (0, {K.KEY_DIP:g}) m (short of the key's stop), got {press_depth_m!r}"
            )
        if gain_per_s is not None and not (np.isfinite(gain_per_s) and 0 < gain_per_s * period <= 1):
            raise ConfigError(f"gain_per_s: expected in (0, 1/period = {1 / period:g}] 1/s, got {gain_per_s!r}")
        self.plant = _arm_plant()
        self.context = self.plant.CreateDefaultContext()
        self.hand = self.plant.GetBodyByName("hand").body_frame()
        self.pad_in_hand = pad_point_in_hand()
        # The point the tracked quantity stands for: the hand's centre or the fingertip's
        # marker (computed from the fingers' layout: once).
        self.centre_in_hand = AIM_POINTS[aim]()
        depth = (press_depth_m or FINGERTIP_PRESS_DEPTH_M) if aim == "fingertip" else PRESS_DEPTH_M
        self.period = float(period)
        n = self.plant.num_positions()
        lim = np.deg2rad(K.ARM_LIMITS_DEG)
        vmax = np.deg2rad(scenario.arm.velocity_limit_deg_s) * np.ones(n)
        vlo, vhi = -vmax, vmax.copy()
        vlo[constrained] = 0.0
        vhi[constrained] = 0.0
        self.home = np.deg2rad(scenario.arm.home_deg)
        params = DifferentialInverseKinematicsParameters(n, n)
        params.set_time_step(self.period)
        params.set_joint_position_limits((lim[:, 0], lim[:, 1]))
        params.set_joint_velocity_limits((vlo, vhi))
        params.set_nominal_joint_position(self.home)
        params.set_joint_centering_gain(POSTURE_GAIN * np.eye(n))
        self.params = params
        self.v_zero = np.zeros(n)
        # The camera model and the key tops' height.
        self.X_WC = X_WEye(scenario)
        self.fx, self.fy, self.cx, self.cy = intrinsics(scenario)
        self.size = np.array([scenario.eye.camera.width, scenario.eye.camera.height], float)
        key_top = float(X_WKeyboard(scenario).translation()[2])  # the white keys' top (keyboard frame z = 0)
        self.pad_height = {0: key_top + clearance_m, 1: key_top - depth}
        # The black keys' footprints (keyboard frame: x from, x to, y from, y to), whose tops
        # stand K.BLACK_KEY_RISE above the white keys': a pad aimed over one hovers and presses
        # that much higher.
        self.X_KW = X_WKeyboard(scenario).inverse()
        self.black_footprints = [
            (k["x"] - k["length"] / 2, k["x"] + k["length"] / 2, k["y"] - k["width"] / 2, k["y"] + k["width"] / 2)
            for k in key_layout()
            if k["black"]
        ]
        self.max_descent_m_s = float(max_descent_m_s)
        self.max_speed_m_s = float(max_speed_m_s)
        # The servo gain as a fraction of the error closed a period: one (the slow task's), or
        # the gain per second times the period (a change of rate is not one of behaviour).
        self.gain_per_s = gain_per_s
        if move_s is not None and not (np.isfinite(move_s) and move_s > 0):
            raise ConfigError(f"move_s: expected the teacher's move between keys in s (> 0), got {move_s!r}")
        self.move_s = move_s
        self.gain = GAIN if gain_per_s is None else float(gain_per_s) * self.period
        self.key_top = key_top
        self.sound_depth_m = scenario.keyboard.sound_fraction * K.KEY_DIP
        self.plant.SetPositions(self.context, self.home)
        X_WH = self.hand.CalcPoseInWorld(self.context)
        self.home_centre_minus_pad = X_WH.multiply(self.centre_in_hand) - X_WH.multiply(self.pad_in_hand)

    def descent_seconds(self) -> float:
        """How long the pad takes to come down from above the keys to its press (s), at its
        fastest descent: the baseline's own lead for the touch reference's rises."""
        if self.gain_per_s is None:  # the slow task's: the descent at its fastest
            return (self.pad_height[0] - self.pad_height[1]) / self.max_descent_m_s
        # At a tempo: its own control loop on the pad's height, tick by tick, from above
        # the keys until the key would sound (the servo's lag aside).
        z, ticks, sound = self.pad_height[0], 0, self.key_top - self.sound_depth_m
        while z > sound and ticks < 1000:
            v = self.gain * (self.pad_height[1] - z) / self.period
            z += self.period * max(v, -min(self.max_descent_m_s, self.max_speed_m_s))
            ticks += 1
        return ticks * self.period

    def press_lead_s(self) -> float:
        """How much earlier than the other references its touch reference's rises are read (s,
        the lookahead's ``press_s``): the slow task's descent time at its fastest; at a
        tempo its own loop's time from above the keys to the key sounding
        (:meth:`descent_seconds`) less the :meth:`tracking_lag_s` every reference is already
        read ahead by."""
        if self.gain_per_s is None:
            return self.descent_seconds()
        return max(0.0, self.descent_seconds() - self.tracking_lag_s())

    def lateral_lead_s(self) -> float:
        """How much further ahead than the other references its visual ones are read (s, the
        lookahead's ``visual_s``): at a tempo its touch rises' lead (:meth:`press_lead_s`), so
        that, its press begun that much early, the pad is over the key when its descent begins, as
        the teacher's finger is (moved across in step with the other references, the pad came
        down while still moving, landed a few mm beside the key's point after a leap and stalled
        short of sounding, held by the key: C4 to G4 in "Twinkle" at 60 beats a minute, in four
        runs of five), but by no more than
        :data:`~drake_mmimit.imitation.timing.LATERAL_LEAD_OF_MOVE` of the teacher's move between
        keys (``move_s``, when given). None in the slow task, whose pad comes down long after it
        has arrived."""
        if self.gain_per_s is None:
            return 0.0
        return lateral_lead_s(self.press_lead_s(), self.move_s)

    def tracking_lag_s(self) -> float:
        """How late its servo follows a moving target (s): 1/gain for a proportional loop on
        a ramp, one period at the slow task's gain (the lookahead's reference lead)."""
        return self.period if self.gain_per_s is None else 1.0 / self.gain_per_s

    def key_rise(self, p_W: np.ndarray) -> float:
        """How far above the white keys' tops the top of the key under the world point p_W
        stands (m): a black key's rise where p_W is over a black key's footprint, 0 over a
        white key (and off the keyboard)."""
        x, y, _ = self.X_KW.multiply(np.asarray(p_W, float))
        for x0, x1, y0, y1 in self.black_footprints:
            if x0 <= x <= x1 and y0 <= y <= y1:
                return K.BLACK_KEY_RISE
        return 0.0

    def pixel(self, p_W: np.ndarray) -> np.ndarray:
        """The eye's pinhole projection of the world point p_W (px)."""
        x, y, z = self.X_WC[:3, :3].T @ (p_W - self.X_WC[:3, 3])
        return np.array([self.fx * x / z + self.cx, self.fy * y / z + self.cy])

    def back_project(self, pixel: np.ndarray, z: float) -> np.ndarray:
        """The world point at height z on the eye's ray through ``pixel``."""
        ray = self.X_WC[:3, :3] @ np.array([(pixel[0] - self.cx) / self.fx, (pixel[1] - self.cy) / self.fy, 1.0])
        origin = self.X_WC[:3, 3]
        return origin + (z - origin[2]) / ray[2] * ray

    def task(
        self,
        q: np.ndarray,
        vision: np.ndarray,
        vision_reference: np.ndarray,
        touch_reference: float,
    ):
        """(V, J, target): the pad's wanted velocity (m/s), its Jacobian (3 x 7) at q and
        its target. The target: the reference pixel, moved by the tracker's offset from the
        model (the hand centre's projection less the tracked centre, so that the tracker's
        bias cancels), back-projected to the height the hand centre has when the pad is
        above the keys (touch reference 0) or pressed into them (1), less the pad's offset.
        The keys' height is the key's under that target: a black key's top is
        :data:`~drake_mmimit.icub_constants.BLACK_KEY_RISE` above the white keys', and a pad aimed
        over one hovers and presses that much higher (aimed at the white keys' height it pressed
        the black key into its stop)."""
        self.plant.SetPositions(self.context, q)
        world = self.plant.world_frame()
        X_WH = self.hand.CalcPoseInWorld(self.context)
        centre, pad = X_WH.multiply(self.centre_in_hand), X_WH.multiply(self.pad_in_hand)
        offset = self.pixel(centre) - np.asarray(vision) * self.size
        pixel = np.asarray(vision_reference) * self.size + offset
        # The teacher's hand is the robot's, held at its home orientation: its centre-to-pad
        # offset is the home pose's.
        to_centre = self.home_centre_minus_pad
        height = self.pad_height[int(touch_reference > 0.5)] + to_centre[2]
        target = self.back_project(pixel, height) - to_centre
        # Where the ray, met at a black key's height, is over that key's footprint, the pad aims at
        # that key: its target stands the key's rise higher (a white key's target is unchanged). At
        # a tempo only: the slow task's pad starts over F#4, 25 mm above the keys, and raised there
        # it played F4 G4 differently (fewer onsets within 50 ms of the teacher's).
        if self.gain_per_s is not None:
            over_black = self.back_project(pixel, height + K.BLACK_KEY_RISE) - to_centre
            if self.key_rise(over_black):
                target = over_black
        J = self.plant.CalcJacobianTranslationalVelocity(
            self.context, JacobianWrtVariable.kV, self.hand, self.pad_in_hand, world, world
        )
        V = self.gain * (target - pad) / self.period
        V[2] = max(V[2], -self.max_descent_m_s)
        speed = np.linalg.norm(V)
        if speed > self.max_speed_m_s:
            V *= self.max_speed_m_s / speed
        return V, J, target

    def step(
        self,
        q: np.ndarray,
        vision: np.ndarray,
        vision_reference: np.ndarray,
        touch_reference: float,
    ) -> np.ndarray:
        """Joint velocities (rad/s) for the next control period."""
        V, J, _ = self.task(q, vision, vision_reference, touch_reference)
        result = DoDifferentialInverseKinematics(q, self.v_zero, V, J, self.params)
        if result.status != DifferentialInverseKinematicsStatus.kSolutionFound or result.joint_velocities is None:
            return np.zeros_like(q)
        return np.asarray(result.joint_velocities)


class DiffIKImitationController(LeafSystem):
    """The model-based baseline as a drop-in for
    :class:`~drake_mmimit.imitation.controller.RangeSearchImitationController`: same tick
    (``period``), same re-stamping (``send_period``) and start, same ``velocity`` and
    ``command_timestamp`` outputs; inputs ``joint_positions`` (rad), ``vision`` and
    ``vision_reference`` (the tracked and the wanted hand centre, normalised image
    coordinates, 2 each), ``vision_valid`` (1) and ``touch_reference`` (1); with ``visual`` =
    "fingertip" the same three for the fingertip's marker (``fingertip``,
    ``fingertip_reference``, ``fingertip_valid``), aimed with the marker's point and pressed
    8.5 mm deep. The command and
    its stamp are discrete state, updated at each tick (the DiffIK solve) and re-stamped at
    each send."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        period: float,
        send_period: float,
        start: float,
        constrained: list[int],
        visual: str = "vision",
        clearance_m: float = CLEARANCE_M,
        max_descent_m_s: float = MAX_DESCENT_M_S,
        max_speed_m_s: float = MAX_PAD_SPEED_M_S,
        gain_per_s: float | None = None,
        press_depth_m: float | None = None,
        move_s: float | None = None,
    ):
        super().__init__()
        # Its model, public: a caller calibrates from it (the lookahead).
        self.planner = DiffIKPlanner(
            scenario,
            period,
            constrained,
            aim=visual,
            clearance_m=clearance_m,
            max_descent_m_s=max_descent_m_s,
            max_speed_m_s=max_speed_m_s,
            gain_per_s=gain_per_s,
            press_depth_m=press_depth_m,
            move_s=move_s,
        )
        n = self.planner.plant.num_positions()
        self._q = self.DeclareVectorInputPort("joint_positions", n)
        self._tracked = self.DeclareVectorInputPort(visual, 2)
        self._valid = self.DeclareVectorInputPort(f"{visual}_valid", 1)
        self._vision = self.DeclareVectorInputPort(f"{visual}_reference", 2)
        self._touch = self.DeclareVectorInputPort("touch_reference", 1)
        self._command = self.DeclareDiscreteState(n)
        self._stamp = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, start, self.update)
        self.DeclarePeriodicDiscreteUpdateEvent(send_period, start, self._send)
        self.DeclareStateOutputPort("velocity", self._command)
        self.DeclareStateOutputPort("command_timestamp", self._stamp)

    def update(self, context, discrete_state) -> None:
        """One control tick (the periodic update it declares): one DiffIK solve."""
        if self._valid.Eval(context)[0] < 0.5:
            v = self.planner.v_zero  # no hand in sight: hold still
        else:
            v = self.planner.step(
                self._q.Eval(context),
                self._tracked.Eval(context),
                self._vision.Eval(context),
                float(self._touch.Eval(context)[0]),
            )
        discrete_state.get_mutable_vector(self._command).SetFromVector(v)
        discrete_state.get_mutable_vector(self._stamp).SetAtIndex(0, context.get_time())

    def _send(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._stamp).SetAtIndex(0, context.get_time())
