"""Every ``.. pydrake_system::`` block names the ports its system really has (issue #7, item 6)."""

import inspect
import re

import numpy as np
import pytest
import yaml

from drake_mmimit.arm import JointVelocityInterface
from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.recorder import SensorimotorRecorder
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.keyboard import KeyboardMonitor, KeyPressForces
from drake_mmimit.perception.hand_tracking import FingertipTracker, HandTracker
from drake_mmimit.perception.proprioception import Proprioception
from drake_mmimit.perception.tactile import TactileBinarizer
from drake_mmimit.scenario import Scenario
from drake_mmimit.settings import Variant
from drake_mmimit.station import MakeStation


def _documented(obj) -> dict:
    doc = inspect.getdoc(obj)
    block = re.search(r"\.\. pydrake_system::\n\n((?:    .*\n?|\n)+)", doc)
    assert block, f"{obj.__name__} has no pydrake_system block"
    return yaml.safe_load(inspect.cleandoc(block.group(1)))


def _ports(system) -> tuple[list[str], list[str]]:
    inputs = [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    return inputs, outputs


PRIMITIVES = ActuationPrimitives(np.ones((2, 3)), 1.0)
CASES = {
    "station": (MakeStation, lambda: MakeStation(Scenario())),
    "arm": (JointVelocityInterface, lambda: JointVelocityInterface([-1, -1], [1, 1], 1.0)),
    "babbling": (BabblingSource, lambda: BabblingSource(PRIMITIVES, 0.05)),
    "keyboard": (KeyboardMonitor, lambda: KeyboardMonitor(["C4", "D4"], 0.01)),
    "tracker": (HandTracker, lambda: HandTracker(32, 24)),
    "fingertip": (FingertipTracker, lambda: FingertipTracker(32, 24)),
    "press_forces": (KeyPressForces, lambda: KeyPressForces({1: 0, 2: 1}, {}, [], None)),
    "binarizer": (TactileBinarizer, lambda: TactileBinarizer()),
    "proprioception": (Proprioception, lambda: Proprioception([-1, -1], [1, 1])),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_documented_ports_are_the_systems_ports_in_order(name):
    documented_on, make = CASES[name]
    doc = _documented(documented_on)
    inputs, outputs = _ports(make())
    assert doc.get("input_ports", []) == inputs
    assert doc.get("output_ports", []) == outputs


def test_the_controllers_documented_ports_follow_its_modalities():
    doc = _documented(RangeSearchImitationController)
    dataset = SensorimotorDataset(
        blocks={"vision": np.zeros((2, 3)), "touch": np.zeros((1, 3))},
        A=np.zeros((2, 3)),
        joint_names=["a", "b"],
        joint_lower=[-1, -1],
        joint_upper=[1, 1],
        duration=2.0,
    )
    dut = RangeSearchImitationController(dataset, {"vision": None, "touch": None}, validity=["vision"])
    inputs, outputs = _ports(dut)
    documented = [p.split(" ")[0] for p in doc["input_ports"]]
    assert documented == ["<modality>", "<modality>_reference", "<modality>_valid", "hearing"]
    assert inputs == ["vision", "vision_reference", "touch", "touch_reference", "vision_valid"]
    assert doc["output_ports"] == outputs
    # With the press a phase of its own, touch is no row of the search and the robot hears.
    phased = RangeSearchImitationController(
        _phase_dataset(),
        {"proprioception": [1], "fingertip": None, "fingertip_depth": None, "touch": None},
        Variant("learned_press").search,
        validity=["fingertip"],
        hearing_size=13,
    )
    inputs, outputs = _ports(phased)
    assert inputs == [
        "proprioception",
        "proprioception_reference",
        "fingertip",
        "fingertip_reference",
        "fingertip_depth",
        "fingertip_depth_reference",
        "fingertip_valid",
        "touch",
        "touch_reference",
        "hearing",
    ]
    assert doc["output_ports"] == outputs


def _phase_dataset() -> SensorimotorDataset:
    rng = np.random.default_rng(0)
    blocks = {
        "proprioception": rng.normal(0, 0.03, (2, 30)),
        "fingertip": rng.normal(0, 0.03, (2, 30)),
        "fingertip_depth": rng.normal(0, 0.03, (1, 30)),
        "touch": rng.choice([-1.0, 0.0, 1.0], (1, 30)),
    }
    return SensorimotorDataset(
        blocks=blocks,
        A=rng.normal(0, 0.1, (2, 30)),
        joint_names=["a", "b"],
        joint_lower=[-1, -1],
        joint_upper=[1, 1],
        duration=2.0,
        normalisation={"fingertip": {"width": 320, "height": 240}, "fingertip_depth": {"near": 0.2, "far": 0.6}},
        start_blocks={m: rng.random(b.shape) for m, b in blocks.items()},
    )


def test_the_recorders_documented_ports_follow_its_modalities():
    doc = _documented(SensorimotorRecorder)
    dut = SensorimotorRecorder({"vision": 2, "touch": 1}, 3, PRIMITIVES, validity=["vision"])
    inputs, _ = _ports(dut)
    assert doc["input_ports"] == [
        "<modality> (one per modality, in order)",
        "velocity",
        "<modality>_valid (for the modalities in ``validity``)",
    ]
    assert inputs == ["vision", "touch", "velocity", "vision_valid"]
