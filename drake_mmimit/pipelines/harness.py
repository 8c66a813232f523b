"""One run skeleton for every experiment: build (station, senses, the experiment's own
systems), simulate with a progress bar, read the eye once at the end, save the replay.

    rig = StartRig(scenario, meshcat=meshcat)          # builder + station + senses
    ... add the experiment's systems to rig.builder ...
    run = BuildRun(rig, scenario)                      # diagram, simulator, initialised
    run.advance(t_end, step=0.05, desc="babbling")      # tqdm; returns the wall time
    image = run.eye_image()                             # one render, on purpose
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from tqdm import tqdm

from drake_mmimit.geometry import keyboard_centre
from drake_mmimit.scenario import Scenario
from drake_mmimit.senses import AddSenses, Senses
from drake_mmimit.station import MakeStation
from drake_mmimit.viz import LookAt, find_visualizer, save_replay

# A replay opens looking at the keyboard from in front of the robot, a little to its left
# and above (world frame: x backwards, y to the robot's right, z up), so that the hand and
# the keys fill the window.
REPLAY_CAMERA_OFFSET = np.array([-0.30, -0.21, 0.24])


def LookAtKeyboard(meshcat: Meshcat, scenario: Scenario) -> None:
    """Points Meshcat's camera (and a replay's opening view) at the scenario's keyboard."""
    target = keyboard_centre(scenario)
    LookAt(meshcat, target, target + REPLAY_CAMERA_OFFSET)


@dataclass
class Rig:
    """A builder holding the station (named ``station``) and, optionally, the senses."""

    builder: DiagramBuilder
    station: Diagram
    senses: Senses | None
    meshcat: Meshcat | None


def StartRig(scenario: Scenario, *, meshcat: Meshcat | None = None, senses: bool = True, teacher: bool = False) -> Rig:
    """A new builder with the scenario's station (with ``teacher``, the teacher's hand in
    it) and (with ``senses``) its three senses."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario, meshcat=meshcat, teacher=teacher))
    found = None
    if senses:
        found = AddSenses(builder=builder, station=station, scenario=scenario, meshcat=meshcat, export=False)
    return Rig(builder, station, found, meshcat)


@dataclass
class Run:
    """A built diagram and its initialised simulator."""

    diagram: Diagram
    simulator: Simulator
    station: Diagram
    senses: Senses | None
    visualizer: MeshcatVisualizer | None
    meshcat: Meshcat | None
    wall_seconds: float = 0.0

    @property
    def context(self):
        return self.simulator.get_mutable_context()

    def station_context(self):
        return self.station.GetMyContextFromRoot(self.context)

    def advance(self, t_end: float, *, step: float, desc: str, progress: bool = True, unit: str = "tick") -> float:
        """Advances to ``t_end`` in steps of ``step`` s with a tqdm bar; returns the wall
        time this call took (also added to ``wall_seconds``)."""
        t0 = self.context.get_time()
        ticks = np.arange(t0 + step, t_end + step - 1e-9, step)
        wall = time.perf_counter()
        for t in tqdm(ticks, desc=desc, unit=unit, disable=not progress, leave=False):
            self.simulator.AdvanceTo(min(float(t), t_end))
        wall = time.perf_counter() - wall
        self.wall_seconds += wall
        return wall

    def eye_image(self) -> np.ndarray:
        """The left eye's RGB image now (one render; a copy, not the renderer's buffer)."""
        return self.station.GetOutputPort("camera.rgb_image").Eval(self.station_context()).data[:, :, :3].copy()

    def save_replay(self, path: str | Path) -> Path:
        """Writes the recorded Meshcat animation as a self-contained HTML file."""
        if self.visualizer is None or self.meshcat is None:
            raise RuntimeError("save_replay: build the run with StartRig(..., meshcat=...) and BuildRun(record=True)")
        return save_replay(self.visualizer, self.meshcat, path)


def BuildRun(rig: Rig, scenario: Scenario, *, record: bool = False) -> Run:
    """Builds ``rig``'s diagram, applies the scenario's simulator config and initialises it;
    with ``record`` (and a meshcat) the visualizer records an animation from the start."""
    diagram = rig.builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    visualizer = None
    if record:
        visualizer = find_visualizer(rig.station)
        visualizer.StartRecording(False)
    simulator.Initialize()
    return Run(diagram, simulator, rig.station, rig.senses, visualizer, rig.meshcat)
