"""Meshcat helpers: Drake's MeshcatVisualizer and ContactVisualizer, and a static HTML
replay of a recorded simulation (opens with no network)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_mmimit.io import write_text_atomic

VISUALIZER_NAME = "meshcat_visualizer"
CONTACT_NEWTONS_PER_METRE = 100.0  # the replay's contact arrows: 1 cm per newton


def OfflineMeshcat() -> Meshcat:
    """A Meshcat for recording a replay file only: Drake's "listening at http://..." line is
    not printed, since nobody is meant to connect to this server (it is gone when the run
    ends). Use ``Meshcat()`` for a live view."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        logger.setLevel(level)


def LookAt(meshcat: Meshcat, target: Sequence[float], camera: Sequence[float]) -> None:
    """Points Meshcat's camera (and so a replay's opening view) from ``camera`` at
    ``target``, both in the world frame (m)."""
    meshcat.SetCameraPose(np.asarray(camera, float), np.asarray(target, float))


def AddMeshcat(builder, plant, scene_graph, meshcat: Meshcat, publish_period: float = 1 / 30) -> MeshcatVisualizer:
    """Adds the illustration visualizer and the contact-force arrows to ``builder``."""
    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=publish_period)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    visualizer.set_name(VISUALIZER_NAME)
    # Contact forces drawn at 1 cm per newton from 0.1 N up: a key's 0.7 N sounding press is a
    # 7 mm arrow at the fingertip (Drake's default, 1 m per 40 N from 1 N, hid it and drew a
    # 40 N press as a metre of line).
    contact = ContactVisualizerParams(
        publish_period=publish_period, newtons_per_meter=CONTACT_NEWTONS_PER_METRE, force_threshold=0.1, radius=0.001
    )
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


class TaxelVisualizer(LeafSystem):
    """Draws the skin's taxels on the hand in Meshcat, lit (red) when on.

    Publishes every ``period`` s (and on ForcedPublish): one transform for the hand's taxel group and a
    visibility change for each taxel whose state changed (recorded with the animation).

    .. pydrake_system::

        name: TaxelVisualizer
        input_ports:
        - taxels
        - body_poses
    """

    def __init__(
        self,
        meshcat: Meshcat,
        table,
        plant,
        hand_body_name: str = "hand",
        period: float = 1 / 30,
        prefix: str = "/taxels",
    ):
        super().__init__()
        self._meshcat = meshcat
        self._prefix = prefix
        self._hand = int(plant.GetBodyByName(hand_body_name).index())
        L = len(table.parts)
        self._lit = np.zeros(L, bool)
        self._paths_on = [f"{prefix}/{i:03d}/on" for i in range(L)]
        for i, (p, r) in enumerate(zip(table.positions, table.radii, strict=True)):
            base = f"{prefix}/{i:03d}"
            meshcat.SetObject(f"{base}/off", Sphere(0.0015), Rgba(0.2, 0.3, 0.9, 1.0))
            meshcat.SetObject(f"{base}/on", Sphere(min(float(r), 0.003)), Rgba(1.0, 0.1, 0.1, 1.0))
            meshcat.SetTransform(base, RigidTransform(p))
            meshcat.SetProperty(f"{base}/on", "visible", False)
        self._taxels = self.DeclareVectorInputPort("taxels", L)
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context) -> None:
        t = context.get_time()
        self._meshcat.SetTransform(self._prefix, self._poses.Eval(context)[self._hand], t)
        lit = self._taxels.Eval(context) > 0.5
        for i in np.flatnonzero(lit != self._lit):
            self._meshcat.SetProperty(self._paths_on[i], "visible", bool(lit[i]), t)
        # A cache of what Meshcat shows (not episode data): only changes are sent.
        self._lit[:] = lit


class EyeFrameRecorder(LeafSystem):
    """Keeps a copy of the camera's RGB frame every ``period`` s, for a video file.

    Its tick is an (unrestricted) update event at the HandTracker's rate and phase, so it
    sees the very frame the tracker reads: the camera renders once for both. The frames
    are display output, like Meshcat's recording, not episode data: they are kept on this
    system (``frames``, ``times``), not in the Context; ``clear()`` empties them.

    .. pydrake_system::

        name: EyeFrameRecorder
        input_ports:
        - color_image
    """

    def __init__(self, width: int, height: int, period: float):
        super().__init__()
        self._image = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        self.frames: list[np.ndarray] = []
        self.times: list[float] = []
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._keep)

    def clear(self) -> None:
        self.frames.clear()
        self.times.clear()

    def _keep(self, context, state) -> EventStatus:
        self.frames.append(self._image.Eval(context).data[:, :, :3].copy())
        self.times.append(context.get_time())
        return EventStatus.Succeeded()
