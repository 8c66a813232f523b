"""Meshcat helpers: Drake's MeshcatVisualizer and ContactVisualizer, and a static HTML
replay of a recorded simulation (opens with no network)."""

from __future__ import annotations

from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

from drake_mmimit.io import write_text_atomic

VISUALIZER_NAME = "meshcat_visualizer"


def AddMeshcat(builder, plant, scene_graph, meshcat: Meshcat, publish_period: float = 1 / 30) -> MeshcatVisualizer:
    """Adds the illustration visualizer and the contact-force arrows to ``builder``."""
    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=publish_period)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    visualizer.set_name(VISUALIZER_NAME)
    contact = ContactVisualizerParams(publish_period=publish_period, newtons_per_meter=40.0, radius=0.002)
    ContactVisualizer.AddToBuilder(builder, plant, meshcat, contact)
    return visualizer


def find_visualizer(diagram) -> MeshcatVisualizer:
    """The MeshcatVisualizer that :func:`AddMeshcat` put in ``diagram`` (or a sub-diagram)."""
    for system in diagram.GetSystems():
        if system.get_name() == VISUALIZER_NAME:
            return system
        if hasattr(system, "GetSystems"):
            try:
                return find_visualizer(system)
            except LookupError:
                pass
    raise LookupError("no MeshcatVisualizer in the diagram: build the station with meshcat=...")


def save_replay(visualizer: MeshcatVisualizer, meshcat: Meshcat, path: str | Path) -> Path:
    """Publishes the recording and writes Meshcat's self-contained static HTML to ``path``."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return write_text_atomic(path, meshcat.StaticHtml())
