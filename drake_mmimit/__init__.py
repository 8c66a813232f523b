"""drake_mmimit: Zambelli & Demiris, "Multimodal Imitation using Self-learned Sensorimotor
Representations" (IROS 2016) as a Drake systems library.

A robot babbles (paper II-A), learns what its motor primitives do to each of its senses, and
imitates a demonstration given in several senses at once (II-B), by range search over what it
learned; a missing sense is inferred from the others (II-C). The reference scene is the
paper's (III): an iCub left arm at a one-octave piano, seen by its left eye, felt by its
fingertip skin.

The public API, what ``drake-mmimit piano`` is built from and a Drake user composes in a
``DiagramBuilder`` of their own (every Add* function takes ``builder=`` and an optional
``prefix=``, so two rigs build in one diagram)::

    import drake_mmimit as dm

    scenario = dm.Scenario()                      # or dm.LoadScenario(filename=...)
    station = builder.AddNamedSystem("station", dm.MakeStation(dm.imitation_scenario(scenario)))
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario)
    piano = dm.AddPianoImitation(builder=builder, station=station, senses=senses, scenario=scenario,
                                 dataset=dataset, demonstration=demonstration)
    ...  # build, simulate to piano.end_time
    result = dm.ReadImitationResult(piano, simulator.get_context())   # the CLI's ImitationResult

- the station and its scenario: :func:`Scenario`, :func:`LoadScenario`, :func:`DumpScenario`,
  :func:`ValidateScenario`, :func:`MakeStation`;
- the senses (II-A): :func:`AddSenses`, :func:`ModalityNormalisation`;
- exploration (II-A): :func:`AddExploration` (any robot), :func:`AddPianoExploration`,
  :func:`babbling_segment`, :func:`ReadExplorationRun`, :func:`join_babbling_segments`, :func:`explore`,
  :class:`SensorimotorDataset`;
- the demonstration (III): :func:`AddDemonstration`, :func:`ReadDemonstrationRun`,
  :func:`demonstrate`, :class:`Demonstration` (with the :class:`TeacherPiece` it records),
  :func:`teacher_scenario`;
- imitation (II-B, II-C): :func:`AddImitation` (any robot), :func:`AddPianoImitation`,
  :func:`ReadImitationResult`, :func:`imitate`, :func:`piano` (the whole job), :func:`write_imitation`,
  :func:`imitation_scenario`,
  :func:`start_proprioception`, :func:`imitation_lookahead`, :class:`ImitationResult`, :class:`Variant`;
- the score (III-A): :func:`strict_score`, :func:`lenient_success`, :func:`clean_success`;
- what the Add* functions return: :class:`Senses` (its tracker's ports :data:`TRACKER_OUTPUTS`),
  :class:`Exploration`, :class:`ExplorationRun`, :class:`BabblingSegment`,
  :class:`DemonstrationRecorder`, :class:`Imitation`, :class:`PianoImitation`, and
  :func:`StationScenario` (what a station was built from);
- the errors (bad input, one line naming the field): :class:`InputError` and its
  :class:`ConfigError`, :class:`ScenarioError`, :class:`DatasetError`, :class:`InputFileError`,
  :class:`OutputPathError`.

Names are imported on first use (PEP 562), so that ``import drake_mmimit.score`` (a pure
core) loads no pydrake.
"""

import importlib as _importlib

#: Each public name -> the module that defines it.
_EXPORTS = {
    "Scenario": "drake_mmimit.scenario",
    "LoadScenario": "drake_mmimit.scenario",
    "DumpScenario": "drake_mmimit.scenario",
    "ValidateScenario": "drake_mmimit.scenario",
    "ImitationConfig": "drake_mmimit.scenario",
    "MakeStation": "drake_mmimit.station",
    "StationScenario": "drake_mmimit.station",
    "AddSenses": "drake_mmimit.senses",
    "Senses": "drake_mmimit.senses",
    "TRACKER_OUTPUTS": "drake_mmimit.senses",
    "ModalityNormalisation": "drake_mmimit.senses",
    "ICUB_MODALITIES": "drake_mmimit.senses",
    "AddExploration": "drake_mmimit.exploration.wiring",
    "ActuationPrimitives": "drake_mmimit.exploration.primitives",
    "SensorimotorDataset": "drake_mmimit.exploration.dataset",
    "Exploration": "drake_mmimit.exploration.wiring",
    "ExplorationRun": "drake_mmimit.exploration.wiring",
    "AddPianoExploration": "drake_mmimit.pipelines.explore",
    "BabblingSegment": "drake_mmimit.pipelines.explore",
    "babbling_segment": "drake_mmimit.pipelines.explore",
    "ReadExplorationRun": "drake_mmimit.pipelines.explore",
    "join_babbling_segments": "drake_mmimit.pipelines.explore",
    "explore": "drake_mmimit.pipelines.explore",
    "run_exploration": "drake_mmimit.pipelines.explore",
    "Demonstration": "drake_mmimit.imitation.demonstration",
    "TeacherPiece": "drake_mmimit.teacher",
    "AddDemonstration": "drake_mmimit.pipelines.demonstrate",
    "DemonstrationRecorder": "drake_mmimit.pipelines.demonstrate",
    "ReadDemonstrationRun": "drake_mmimit.pipelines.demonstrate",
    "teacher_scenario": "drake_mmimit.pipelines.demonstrate",
    "demonstrate": "drake_mmimit.pipelines.demonstrate",
    "run_demonstration": "drake_mmimit.pipelines.demonstrate",
    "AddImitation": "drake_mmimit.imitation.wiring",
    "Imitation": "drake_mmimit.imitation.wiring",
    "imitation_lookahead": "drake_mmimit.imitation.wiring",
    "RangeSearchImitationController": "drake_mmimit.imitation.controller",
    "DiffIKImitationController": "drake_mmimit.imitation.diffik",
    "AddPianoImitation": "drake_mmimit.pipelines.piano_imitation",
    "PianoImitation": "drake_mmimit.pipelines.piano_imitation",
    "ReadImitationResult": "drake_mmimit.pipelines.imitation_logs",
    "ImitationResult": "drake_mmimit.pipelines.imitation_result",
    "imitation_scenario": "drake_mmimit.pipelines.piano_imitation",
    "start_proprioception": "drake_mmimit.pipelines.piano_imitation",
    "imitate": "drake_mmimit.pipelines.imitate",
    "piano": "drake_mmimit.pipelines.piano",
    "write_imitation": "drake_mmimit.pipelines.imitation_files",
    "Variant": "drake_mmimit.settings",
    "strict_score": "drake_mmimit.score",
    "lenient_success": "drake_mmimit.score",
    "clean_success": "drake_mmimit.score",
    # The errors: bad input refused where it enters, each message one line naming the field.
    "InputError": "drake_mmimit.errors",
    "ConfigError": "drake_mmimit.errors",
    "ScenarioError": "drake_mmimit.errors",
    "DatasetError": "drake_mmimit.errors",
    "InputFileError": "drake_mmimit.errors",
    "OutputPathError": "drake_mmimit.errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'drake_mmimit' has no attribute {name!r}; the public API is {__all__}")
    value = getattr(_importlib.import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    """The public API and the module's own dunder names (no helper of this file)."""
    return sorted({n for n in globals() if n.startswith("__")} | set(__all__))
