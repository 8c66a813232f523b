"""The robot's three senses of the paper (section II-A) wired to a station.

``AddSenses(builder, station, scenario)`` adds the HandTracker (vision), TactileSkin and
TactileBinarizer (touch) and Proprioception, connected to the station's ports, and exports
``hand_position``, ``touch``, ``taxels``, ``proprioception`` (and ``pressure``,
``hand_position_valid``, ``num_features``).
"""

from dataclasses import dataclass, field

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.perception.hand_tracking import HandTracker
from drake_mmimit.perception.optical_flow import FlowTrackerConfig
from drake_mmimit.perception.proprioception import Proprioception
from drake_mmimit.perception.tactile import TactileBinarizer, TactileSkin
from drake_mmimit.perception.touch import TaxelTable
from drake_mmimit.seeding import derive_seed
from drake_mmimit.viz import TaxelVisualizer


@dataclass
class TrackerConfig:
    """HandTracker: its rate (the camera renders only on these ticks) and the flow core."""

    period: float = 1.0 / 15.0
    flow: FlowTrackerConfig = field(default_factory=FlowTrackerConfig)


@dataclass
class SkinConfig:
    """TactileSkin and TactileBinarizer (the paper's p_l, p and p~)."""

    period: float = 0.02
    include_palm: bool = False
    blink_probability: float = 0.0
    window: int = 10
    threshold: float = 0.1


@dataclass
class SensesConfig:
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)


@dataclass
class Senses:
    """The sense systems added by :func:`AddSenses`."""

    hand_tracker: object
    tactile_skin: object
    tactile_binarizer: object
    proprioception: object


def AddSenses(builder, station, scenario, meshcat=None, export: bool = True) -> Senses:
    """Adds and wires the senses of ``scenario`` to ``station`` (a MakeStation diagram
    already added to ``builder``); exports their outputs when ``export``."""
    from drake_mmimit.station import ARM_INSTANCE, models_dir  # station imports this module

    cfg = scenario.senses
    cam = scenario.eye.camera
    tracker = builder.AddNamedSystem(
        "hand_tracker", HandTracker(cam.width, cam.height, cfg.tracker.period, cfg.tracker.flow)
    )
    builder.Connect(station.GetOutputPort("camera.rgb_image"), tracker.GetInputPort("color_image"))

    plant = station.GetSubsystemByName("plant")
    scene_graph = station.GetSubsystemByName("scene_graph")
    table = TaxelTable.load(models_dir() / "icub_left_hand_taxels.csv")
    skin = builder.AddNamedSystem(
        "tactile_skin",
        TactileSkin(
            plant,
            scene_graph,
            table,
            model_instance_name=ARM_INSTANCE,
            period=cfg.skin.period,
            include_palm=cfg.skin.include_palm,
            blink_probability=cfg.skin.blink_probability,
            seed=derive_seed(scenario.random_seed, "tactile_skin.blink"),
        ),
    )
    builder.Connect(station.GetOutputPort("contact_results"), skin.GetInputPort("contact_results"))
    builder.Connect(station.GetOutputPort("body_poses"), skin.GetInputPort("body_poses"))
    binarizer = builder.AddNamedSystem(
        "tactile_binarizer", TactileBinarizer(cfg.skin.period, cfg.skin.window, cfg.skin.threshold)
    )
    builder.Connect(skin.GetOutputPort("pressure"), binarizer.GetInputPort("pressure"))

    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    proprioception = builder.AddNamedSystem("proprioception", Proprioception(lim[:, 0], lim[:, 1]))
    builder.Connect(station.GetOutputPort(f"{ARM_INSTANCE}.position_measured"), proprioception.get_input_port())

    if meshcat is not None:
        viz = builder.AddNamedSystem("taxel_visualizer", TaxelVisualizer(meshcat, skin.table, plant))
        builder.Connect(skin.GetOutputPort("taxels"), viz.GetInputPort("taxels"))
        builder.Connect(station.GetOutputPort("body_poses"), viz.GetInputPort("body_poses"))

    if export:
        builder.ExportOutput(tracker.GetOutputPort("hand_position"), "hand_position")
        builder.ExportOutput(tracker.GetOutputPort("valid"), "hand_position_valid")
        builder.ExportOutput(tracker.GetOutputPort("num_features"), "num_features")
        builder.ExportOutput(binarizer.GetOutputPort("touch"), "touch")
        builder.ExportOutput(skin.GetOutputPort("taxels"), "taxels")
        builder.ExportOutput(skin.GetOutputPort("pressure"), "pressure")
        builder.ExportOutput(proprioception.get_output_port(), "proprioception")
    return Senses(tracker, skin, binarizer, proprioception)
