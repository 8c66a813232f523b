"""The robot's three senses of the paper (section II-A) wired to a station, and the
vocabulary of modalities that the dataset, the demonstration and imitation share.

``AddSenses(builder=..., station=..., scenario=...)`` adds the HandTracker (vision),
TactileSkin and TactileBinarizer (touch) and Proprioception, connected to the station's
ports, and exports ``hand_position``, ``touch``, ``taxels``, ``proprioception`` (and
``pressure``, ``hand_position_valid``, ``num_features``). ``prefix`` names every system it
adds (two rigs in one diagram); ``hand_tracker`` is the swap point for one's own tracker.

Each modality is normalised as the paper does; :func:`ModalityNormalisation` gives that
normalisation as data (the joint limits, the image size, the touch filter), so that a
dataset and a demonstration can be compared by a machine, not by reading prose.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from pydrake.geometry import GeometryId, Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError
from drake_mmimit.naming import add_named, check_in_builder, check_prefix, prefixed
from drake_mmimit.perception.hand_tracking import FingertipTracker, HandTracker, PixelNoise
from drake_mmimit.perception.proprioception import Proprioception
from drake_mmimit.perception.tactile import TactileBinarizer, TactileSkin
from drake_mmimit.perception.touch import TaxelTable
from drake_mmimit.plumbing import ARM_INSTANCE, TAXEL_TABLE, models_dir
from drake_mmimit.scenario import Scenario
from drake_mmimit.seeding import derive_seed
from drake_mmimit.viz import TaxelVisualizer

#: The modalities on the iCub station and their sizes (rows of S_m): the paper's three
#: (Eq. 2-4) and the hand's orientation in the image, a second visual row of our own.
ICUB_MODALITIES: dict[str, int] = {
    "proprioception": len(K.ARM_JOINT_NAMES),
    "vision": 2,
    "touch": 1,
    "orientation": 1,
    "fingertip": 2,
    "fingertip_depth": 1,
}

#: How the iCub's fingertip collision geometries are named in our model: ``<part>_tip_collision``.
TIP_GEOMETRY_SUFFIX = "_tip_collision"
PALM_GEOMETRY = "palm_collision"


def ModalityNormalisation(scenario: Scenario) -> dict[str, dict]:
    """The normalisation of each iCub modality as machine-readable data (paper II-A).

    - proprioception: ``(q - lower) / (upper - lower)`` per joint (``lower``, ``upper`` in rad);
    - vision: the hand's centre in pixels / (``width``, ``height``) of the eye's image;
    - touch: p~, the mean of the fingertip taxels filtered over ``window`` samples of
      ``period`` s and thresholded at ``threshold``, in {0, 1};
    - orientation: the hand region's principal-axis angle / pi + 1/2, in [0, 1].
    """
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    skin = scenario.senses.skin
    cam = scenario.eye.camera
    return {
        "proprioception": {
            "kind": "joint_limits",
            "formula": "(q - lower) / (upper - lower)",
            "joint_names": list(K.ARM_JOINT_NAMES),
            "lower": lim[:, 0].tolist(),
            "upper": lim[:, 1].tolist(),
        },
        "vision": {
            "kind": "image",
            "formula": "pixel / (width, height)",
            "width": int(cam.width),
            "height": int(cam.height),
        },
        "orientation": {
            "kind": "angle",
            "formula": "principal-axis angle of the hand's colour region in the image / pi + 1/2",
            "width": int(cam.width),
            "height": int(cam.height),
        },
        "fingertip": {
            "kind": "image",
            "formula": "the playing fingertip marker's centroid in pixels / (width, height)",
            "width": int(cam.width),
            "height": int(cam.height),
        },
        "fingertip_depth": {
            "kind": "depth",
            "formula": "(z - near) / (far - near), z the eye's depth (m, its axis) at the fingertip marker's pixels",
            "near": float(scenario.senses.tracker.depth_range_m[0]),
            "far": float(scenario.senses.tracker.depth_range_m[1]),
        },
        "touch": {
            "kind": "binary",
            "formula": "mean of the taxels, filtered over window samples, > threshold",
            "taxels": K.TAXELS_PER_FINGERTIP * len(K.FINGER_NAMES),
            "window": int(skin.window),
            "period": float(skin.period),
            "threshold": float(skin.threshold),
        },
    }


@dataclass
class Senses:
    """The sense systems added by :func:`AddSenses`."""

    hand_tracker: HandTracker
    tactile_skin: TactileSkin
    tactile_binarizer: TactileBinarizer
    proprioception: Proprioception
    fingertip_tracker: FingertipTracker

    def systems(self) -> dict[str, LeafSystem]:
        """``senses.<field>`` -> each sense system (what a pipeline checks is in its builder)."""
        return {f"senses.{f.name}": getattr(self, f.name) for f in fields(self)}

    def modality_ports(self) -> dict[str, OutputPort]:
        """Each modality of :data:`ICUB_MODALITIES` -> the output port that senses it (no
        orientation when one's own tracker has no ``hand_orientation`` output)."""
        ports = {
            "proprioception": self.proprioception.GetOutputPort("proprioception"),
            "vision": self.hand_tracker.GetOutputPort("hand_position"),
            "touch": self.tactile_binarizer.GetOutputPort("touch"),
            "orientation": None,
            "fingertip": self.fingertip_tracker.GetOutputPort("fingertip_position"),
            "fingertip_depth": self.fingertip_tracker.GetOutputPort("fingertip_depth"),
        }
        if self.hand_tracker.HasOutputPort("hand_orientation"):
            ports["orientation"] = self.hand_tracker.GetOutputPort("hand_orientation")
        else:
            del ports["orientation"]
        return ports

    def validity_ports(self) -> dict[str, OutputPort]:
        """The modalities whose sample can be invalid -> the port that says so (1 = valid)."""
        valid = self.hand_tracker.GetOutputPort("valid")
        ports = {
            "vision": valid,
            "orientation": valid,
            "fingertip": self.fingertip_tracker.GetOutputPort("fingertip_valid"),
            "fingertip_depth": self.fingertip_tracker.GetOutputPort("fingertip_valid"),
        }
        return {m: p for m, p in ports.items() if m in self.modality_ports()}


#: What one's own hand tracker must have (:func:`AddSenses`'s ``hand_tracker``): an input
#: ``color_image`` (the eye's ImageRgba8U) and outputs ``hand_position`` (2: the hand's centre
#: / (width, height), in [0, 1]) and ``valid`` (1: 1 when tracked); ``hand_orientation`` (1) and
#: ``num_features`` (1) are optional.
TRACKER_OUTPUTS: dict[str, int] = {"hand_position": 2, "valid": 1}

#: The station's ports the senses read (:func:`~drake_mmimit.station.MakeStation` exports them).
STATION_OUTPUTS = (
    "camera.rgb_image",
    "camera.depth_image",
    "contact_results",
    "body_poses",
    f"{ARM_INSTANCE}.position_measured",
)


def _check_station(station) -> None:
    if not isinstance(station, Diagram):
        raise ConfigError(
            f"station: expected the MakeStation diagram added to the builder, got {type(station).__name__}"
        )
    missing = [p for p in STATION_OUTPUTS if not station.HasOutputPort(p)]
    if missing:
        raise ConfigError(f"station: expected a MakeStation diagram, it has no output ports {missing}")


def _check_tracker(tracker) -> None:
    if not isinstance(tracker, LeafSystem):
        raise ConfigError(f"hand_tracker: expected a LeafSystem, got {type(tracker).__name__}")
    if not tracker.HasInputPort("color_image"):
        raise ConfigError("hand_tracker: expected an input port 'color_image' (the eye's image)")
    for name, size in TRACKER_OUTPUTS.items():
        if not tracker.HasOutputPort(name):
            raise ConfigError(f"hand_tracker: expected an output port {name!r} of size {size} (see TRACKER_OUTPUTS)")
        got = tracker.GetOutputPort(name).size()
        if got != size:
            raise ConfigError(f"hand_tracker.{name}: expected a {size}-vector, got a {got}-vector")


def FingertipGeometries(plant, scene_graph, hand_body, parts) -> dict[GeometryId, str]:
    """The collision geometries of our iCub hand that carry taxels: ``<part>_tip_collision``
    for each fingertip part and ``palm_collision`` for the palm (the names
    :mod:`drake_mmimit.model_writer` gives them). Another robot passes its own mapping to
    :class:`~drake_mmimit.perception.tactile.TactileSkin`."""
    inspector = scene_graph.model_inspector()
    found = {}
    for gid in plant.GetCollisionGeometriesForBody(hand_body):
        name = inspector.GetName(gid).split("::")[-1]
        if name.endswith(TIP_GEOMETRY_SUFFIX):
            part = name[: -len(TIP_GEOMETRY_SUFFIX)]
        elif name == PALM_GEOMETRY:
            part = "palm"
        else:
            continue
        if part in parts:
            found[gid] = part
    return found


def _add_eye(builder, station, scenario: Scenario, hand_tracker, name):
    """The eye (II-A's vision): the trial's pixel noise, the hand's tracker and the fingertip's."""
    cfg = scenario.senses
    cam = scenario.eye.camera
    noise = scenario.noise
    image = station.GetOutputPort("camera.rgb_image")
    if noise.pixel_std > 0:  # the trial's pixel noise, between the eye and both trackers
        pixels = add_named(
            builder,
            name("eye_noise"),
            PixelNoise(
                cam.width,
                cam.height,
                noise.pixel_std,
                derive_seed(scenario.random_seed, "eye.pixel_noise"),
                cfg.tracker.period,
            ),
        )
        builder.Connect(image, pixels.get_input_port())
        image = pixels.get_output_port()
    if hand_tracker is None:
        hand_tracker = HandTracker(cam.width, cam.height, cfg.tracker.period, cfg.tracker.flow, cfg.tracker.offset)
    tracker = add_named(builder, name("hand_tracker"), hand_tracker)
    builder.Connect(image, tracker.GetInputPort("color_image"))
    fingertip = add_named(
        builder,
        name("fingertip_tracker"),
        FingertipTracker(
            cam.width,
            cam.height,
            cfg.tracker.period,
            cfg.tracker.marker,
            cfg.tracker.offset,
            depth_range=tuple(cfg.tracker.depth_range_m),
            depth_noise_std=noise.depth_std_mm / 1000.0,
            seed=derive_seed(scenario.random_seed, "eye.depth_noise"),
        ),
    )
    builder.Connect(image, fingertip.GetInputPort("color_image"))
    builder.Connect(station.GetOutputPort("camera.depth_image"), fingertip.GetInputPort("depth_image"))
    builder.Connect(tracker.GetOutputPort("hand_position"), fingertip.GetInputPort("hand_position"))
    builder.Connect(tracker.GetOutputPort("valid"), fingertip.GetInputPort("hand_valid"))
    return tracker, fingertip


def _add_skin(builder, station, scenario: Scenario, name):
    """Touch (II-A): the fingertip taxels and the paper's binarised, filtered p~."""
    cfg = scenario.senses
    noise = scenario.noise
    plant = station.GetSubsystemByName("plant")
    scene_graph = station.GetSubsystemByName("scene_graph")
    table = TaxelTable.load(models_dir() / TAXEL_TABLE).select(cfg.skin.include_palm)
    hand = plant.GetBodyByName("hand", plant.GetModelInstanceByName(ARM_INSTANCE))
    skin = add_named(
        builder,
        name("tactile_skin"),
        TactileSkin(
            table,
            FingertipGeometries(plant, scene_graph, hand, set(table.parts)),
            int(hand.index()),
            period=cfg.skin.period,
            blink_probability=noise.taxel_blink_probability,
            seed=derive_seed(scenario.random_seed, "tactile_skin.blink"),
            min_force=cfg.skin.min_force_n,
        ),
    )
    builder.Connect(station.GetOutputPort("contact_results"), skin.GetInputPort("contact_results"))
    builder.Connect(station.GetOutputPort("body_poses"), skin.GetInputPort("body_poses"))
    binarizer = add_named(
        builder, name("tactile_binarizer"), TactileBinarizer(cfg.skin.period, cfg.skin.window, cfg.skin.threshold)
    )
    builder.Connect(skin.GetOutputPort("pressure"), binarizer.GetInputPort("pressure"))
    return skin, binarizer, plant


def _export(builder, name, tracker, skin, binarizer, proprioception, fingertip) -> None:
    """The senses' outputs as the diagram's own ports (named with the rig's prefix)."""
    builder.ExportOutput(tracker.GetOutputPort("hand_position"), name("hand_position"))
    builder.ExportOutput(tracker.GetOutputPort("valid"), name("hand_position_valid"))
    if tracker.HasOutputPort("num_features"):
        builder.ExportOutput(tracker.GetOutputPort("num_features"), name("num_features"))
    builder.ExportOutput(binarizer.GetOutputPort("touch"), name("touch"))
    builder.ExportOutput(skin.GetOutputPort("taxels"), name("taxels"))
    builder.ExportOutput(skin.GetOutputPort("pressure"), name("pressure"))
    builder.ExportOutput(proprioception.GetOutputPort("proprioception"), name("proprioception"))
    builder.ExportOutput(fingertip.GetOutputPort("fingertip_position"), name("fingertip_position"))
    builder.ExportOutput(fingertip.GetOutputPort("fingertip_valid"), name("fingertip_valid"))
    builder.ExportOutput(fingertip.GetOutputPort("fingertip_depth"), name("fingertip_depth"))


def AddSenses(
    *,
    builder: DiagramBuilder,
    station: Diagram,
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    export: bool = True,
    prefix: str = "",
    hand_tracker: LeafSystem | None = None,
) -> Senses:
    """Adds and wires the senses of ``scenario`` (paper II-A) to ``station`` (a MakeStation
    diagram already added to ``builder``); exports their outputs when ``export``.

    ``prefix`` names every system added (and every exported port): ``"<prefix>.hand_tracker"``,
    so that two rigs build in one diagram. ``hand_tracker``: one's own tracker in place of the
    HandTracker (its ports: :data:`TRACKER_OUTPUTS`); it is added to ``builder`` here, fed the
    eye's image (after the trial's pixel noise), and the fingertip's marker is carried with its
    ``hand_position``."""
    check_prefix(prefix)
    _check_station(station)
    if hand_tracker is not None:
        _check_tracker(hand_tracker)
    check_in_builder(builder, {"station": station})
    name = lambda n: prefixed(prefix, n)  # noqa: E731
    noise = scenario.noise
    tracker, fingertip = _add_eye(builder, station, scenario, hand_tracker, name)
    skin, binarizer, plant = _add_skin(builder, station, scenario, name)
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    proprioception = add_named(
        builder,
        name("proprioception"),
        Proprioception(
            lim[:, 0],
            lim[:, 1],
            noise_std=np.deg2rad(noise.encoder_std_deg),
            seed=derive_seed(scenario.random_seed, "proprioception.encoders"),
        ),
    )
    builder.Connect(station.GetOutputPort(f"{ARM_INSTANCE}.position_measured"), proprioception.get_input_port())

    if meshcat is not None:
        viz = add_named(builder, name("taxel_visualizer"), TaxelVisualizer(meshcat, skin.table, plant))
        builder.Connect(skin.GetOutputPort("taxels"), viz.GetInputPort("taxels"))
        builder.Connect(station.GetOutputPort("body_poses"), viz.GetInputPort("body_poses"))

    if export:
        _export(builder, name, tracker, skin, binarizer, proprioception, fingertip)
    return Senses(tracker, skin, binarizer, proprioception, fingertip)
