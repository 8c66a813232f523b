"""Issue #29: the library a Drake user composes. The README's hand-wired diagram is the run
``drake-mmimit piano`` makes, bit for bit; two rigs with prefixes build and run in one
diagram; a mis-wiring is a one-line error naming it; every Python snippet of the README and of
docs/ runs as written.

One note (F4 alone, at the paper's timing) and N = 6, shared by the tests of this module (the
README's own snippet makes them)."""

import contextlib
import copy
import functools
import inspect
import io
import json
import re
import subprocess
import sys
import typing
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import Value
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.sensors import ImageRgba8U

import drake_mmimit as dm
from drake_mmimit.cli import main
from drake_mmimit.errors import ConfigError, DatasetError, ScenarioError
from drake_mmimit.geometry import arm_start_deg

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
#: The pages whose ```python blocks run as written: the README and every page of docs/ (a block
#: not meant to run is fenced as ```text; tests/unit/test_structure.py refuses an unnamed fence).
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
#: The first line of the README's hand-wired piano.
BY_HAND = "# A diagram of one's own: what drake-mmimit piano runs."


def python_snippets(page: Path = README) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", page.read_text(), re.S | re.M)


def _run(code: str, page: Path = README) -> dict:
    namespace = {"__name__": "readme_snippet"}
    exec(compile(code, str(page), "exec"), namespace)
    return namespace


@pytest.fixture(scope="module")
def by_hand() -> dict:
    """The README's hand-wired piano, run as written; ``printed``: what it printed."""
    (code,) = [c for c in python_snippets(README) if c.startswith(BY_HAND)]
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        namespace = _run(code)
    return {**namespace, "printed": printed.getvalue()}


def _imitation(builder, station, senses, scenario, learned, **kwargs):
    """AddPianoImitation of ``learned``'s dataset and demonstration (a fixture's dict)."""
    wired = {"builder": builder, "station": station, "senses": senses, "scenario": scenario}
    return dm.AddPianoImitation(**wired, dataset=learned["dataset"], demonstration=learned["demonstration"], **kwargs)


def test_the_readme_diagram_wired_by_hand_plays_its_note(by_hand):
    """The first run a Drake user makes by hand: the learned controller on 6 primitives plays
    the teacher's F4, and the snippet prints the verdict saying so."""
    assert by_hand["printed"].startswith("NOTE-ACCURATE (1/1 windows right"), by_hand["printed"]
    assert by_hand["summary"]["note_accurate"] is True
    assert by_hand["scenario"].imitation.controller == "range_search"  # the learned one, not the model-based diffik


@pytest.fixture(scope="module")
def by_cli(by_hand, tmp_path_factory) -> Path:
    """``drake-mmimit piano`` on the snippet's scenario (seed 0, N = 6, in this process)."""
    folder = tmp_path_factory.mktemp("piano")
    scenario_file = folder / "scenario.yaml"
    scenario_file.write_text(dm.DumpScenario(by_hand["scenario"]))
    out = folder / "out"
    argv = ["piano", "--primitives", "6", "--seed", "0", "--workers", "1", "--scenario", str(scenario_file)]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def _npz(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def test_the_readme_diagram_wired_by_hand_is_the_piano_run_bit_for_bit(by_hand, by_cli, tmp_path):
    """Must-show 1: the dataset, the demonstration, the commands and the verdict."""
    dataset = by_hand["dataset"]
    assert dataset.N == 6 and dataset.seed == 0
    assert dm.SensorimotorDataset.load(by_cli / "exploration" / "dataset.npz").equals(dataset)
    cli_demo = _npz(by_cli / "demonstration" / "demonstration.npz")
    hand_demo = _npz(by_hand["demonstration"].save(tmp_path / "demonstration.npz"))
    assert sorted(cli_demo) == sorted(hand_demo)
    assert all(np.array_equal(cli_demo[k], hand_demo[k]) for k in cli_demo), [
        k for k in cli_demo if not np.array_equal(cli_demo[k], hand_demo[k])
    ]
    result = by_hand["result"]
    saved = json.loads((by_cli / "result.json").read_text())
    written = dm.write_imitation(result, tmp_path / "by_hand")
    ours = json.loads((tmp_path / "by_hand" / "result.json").read_text())
    assert ours["series"] == saved["series"]  # every tick's executed and reference, the notes
    for key in ("verdict", "strict", "note_accurate", "notes_played", "press_forces", "errors_normalised"):
        assert ours[key] == saved[key], key
    assert result.summary()["verdict"] == saved["verdict"] and written["notes_played"] == saved["notes_played"]
    # result.json is the summary with its series and the files written, nothing else.
    whole = {**result.summary(), "series": result.series(), "files": written["files"]}
    assert json.dumps(ours, sort_keys=True) == json.dumps(whole, sort_keys=True)
    assert set(written["files"]) == set(saved["files"]) - {"replay"}  # the Meshcat replay is the command's own
    assert len(result.frames) == len(result.frame_times) > 10
    # The commands, tick by tick: imitate() (what the command runs) on the command's own inputs.
    again = dm.imitate(
        dm.SensorimotorDataset.load(by_cli / "exploration" / "dataset.npz"),
        dm.Demonstration.load(by_cli / "demonstration" / "demonstration.npz"),
        by_hand["scenario"],
        progress=False,
        record=False,
    )
    assert result.commands.shape == (len(result.times), 7) and np.abs(result.commands).max() > 0
    assert np.array_equal(again.commands, result.commands)
    assert np.array_equal(again.joint_positions, result.joint_positions)
    assert again.summary()["verdict"] == saved["verdict"]


def test_a_babbling_in_segments_wired_by_hand_is_run_exploration_bit_for_bit():
    """What explore() adds beyond wiring (each segment's posture, eye rate and seed, and the
    join) is public: two segments babbled by hand and joined equal run_exploration's."""
    scenario = dm.Scenario()
    scenario.exploration.segment_primitives = 2  # 3 primitives: segments of 2 and 1
    runs = []
    for k in range(2):
        segment = dm.babbling_segment(scenario, 3, k)
        builder = DiagramBuilder()
        station = builder.AddNamedSystem("station", dm.MakeStation(segment.scenario))
        senses = dm.AddSenses(builder=builder, station=station, scenario=segment.scenario)
        babbling = dm.AddPianoExploration(
            builder=builder, station=station, senses=senses, scenario=segment.scenario, primitives=segment.primitives
        )
        simulator = Simulator(builder.Build())
        ApplySimulatorConfig(segment.scenario.simulator_config, simulator)
        simulator.Initialize()
        simulator.AdvanceTo(segment.primitives.end_time + babbling.send_period)
        runs.append(
            dm.ReadExplorationRun(babbling, simulator.get_context(), segment.scenario, provenance=segment.provenance)
        )
    assert [r.dataset.N for r in runs] == [2, 1]
    joined = dm.join_babbling_segments(scenario, 3, runs)
    expected = dm.run_exploration(scenario, 3, progress=False)
    assert joined.dataset.equals(expected.dataset)
    assert np.array_equal(joined.times, expected.times) and np.array_equal(joined.command, expected.command)
    assert all(np.array_equal(joined.signals[m], expected.signals[m], equal_nan=True) for m in expected.signals)
    with pytest.raises(ConfigError, match=r"^runs: expected one per segment of the babbling of 3, 2, got 1$"):
        dm.join_babbling_segments(scenario, 3, runs[:1])


def _imitation_rig(builder, scenario, dataset, demonstration, prefix):
    playing = dm.imitation_scenario(scenario)
    station = builder.AddNamedSystem(f"{prefix}.station", dm.MakeStation(playing))
    senses = dm.AddSenses(builder=builder, station=station, scenario=playing, prefix=prefix)
    return dm.AddPianoImitation(
        builder=builder,
        station=station,
        senses=senses,
        scenario=playing,
        dataset=dataset,
        demonstration=demonstration,
        prefix=prefix,
    )


def _simulate(builder, t_end: float):
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(t_end)
    return simulator.get_context()


def test_two_rigs_with_their_own_prefixes_build_and_run_in_one_diagram(by_hand):
    """Must-show 2: two variants side by side (the default and the paper's), 1 s simulated;
    the default's rig runs as it runs alone."""
    scenario, dataset, demonstration = by_hand["scenario"], by_hand["dataset"], by_hand["demonstration"]
    paper = copy.deepcopy(scenario)
    dm.Variant("paper").apply(paper.imitation)
    builder = DiagramBuilder()
    left = _imitation_rig(builder, scenario, dataset, demonstration, "left")
    right = _imitation_rig(builder, paper, dataset, demonstration, "right")
    context = _simulate(builder, 1.0)
    both = left.imitation.read(context), right.imitation.read(context)
    assert all(len(log["time"]) == 3 for log in both)  # ticks at 0.2, 0.4 and 0.6 s past the start
    rows = left.imitation.rows, right.imitation.rows
    assert "fingertip" in rows[0] and "vision" in rows[1] and "fingertip" not in rows[1]  # each its own variant
    assert not np.array_equal(both[0]["commands"], both[1]["commands"])
    assert [s.get_name() for s in (left.imitation.controller, right.imitation.controller)] == [
        "left.imitation_controller",
        "right.imitation_controller",
    ]
    alone = DiagramBuilder()
    solo = _imitation_rig(alone, scenario, dataset, demonstration, "left")
    single = solo.imitation.read(_simulate(alone, 1.0))
    assert all(np.array_equal(single[k], both[0][k]) for k in single)


def test_the_logs_count_the_control_ticks_when_the_simulator_publishes_every_step(by_hand):
    """``SimulatorConfig(publish_every_time_step=True)`` forces a publish at every step; the
    logs record on their own period only, so the ticks read back are the same."""
    logged = []
    for every_step in (False, True):
        builder = DiagramBuilder()
        piano = _imitation_rig(builder, by_hand["scenario"], by_hand["dataset"], by_hand["demonstration"], "rig")
        simulator = Simulator(builder.Build())
        ApplySimulatorConfig(SimulatorConfig(publish_every_time_step=every_step), simulator)
        simulator.AdvanceTo(1.0)
        logged.append((piano.imitation.read(simulator.get_context()), piano.press_log.read(simulator.get_context())))
    (ticks, presses), (ticks_every_step, presses_every_step) = logged
    assert len(ticks["time"]) == 3 and len(ticks_every_step["time"]) == 3
    assert all(np.array_equal(ticks[k], ticks_every_step[k]) for k in ticks)
    assert np.array_equal(presses["time"], presses_every_step["time"])


def test_one_s_own_reference_source_stands_in_for_the_demonstration_s(by_hand):
    """The swap point of AddImitation (through AddPianoImitation): the fingertip's reference
    from a source of one's own, read as it is and logged as the reference."""
    scenario = by_hand["scenario"]
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(scenario))
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario)
    target = builder.AddNamedSystem("my_target", ConstantVectorSource([0.40, 0.55]))
    piano = dm.AddPianoImitation(
        builder=builder,
        station=station,
        senses=senses,
        scenario=scenario,
        dataset=by_hand["dataset"],
        demonstration=by_hand["demonstration"],
        references={"fingertip": target.get_output_port()},
    )
    assert "fingertip" not in piano.imitation.references and "touch" in piano.imitation.references
    logged = piano.imitation.read(_simulate(builder, 1.0))
    assert len(logged["time"]) == 3 and np.all(logged["fingertip_reference"] == [0.40, 0.55])
    wrong = r"^controller input 'fingertip_reference': expected a 2-vector, got a 1-vector$"
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(scenario))
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario)
    with pytest.raises(ConfigError, match=wrong):
        _imitation(
            builder, station, senses, scenario, by_hand, references={"fingertip": senses.modality_ports()["touch"]}
        )


def test_two_rigs_under_one_prefix_are_refused_in_one_line_before_drake_aborts(by_hand):
    builder = DiagramBuilder()
    scenario = by_hand["scenario"]
    station = builder.AddNamedSystem("a.station", dm.MakeStation(scenario))
    dm.AddSenses(builder=builder, station=station, scenario=scenario, prefix="rig")
    other = builder.AddNamedSystem("b.station", dm.MakeStation(scenario))
    with pytest.raises(ConfigError, match=r"^prefix: a system named 'rig.eye_noise' is already in the builder") as e:
        dm.AddSenses(builder=builder, station=other, scenario=scenario, prefix="rig")
    assert len(str(e.value).splitlines()) == 1


# ---------------------------------------------------------------------------- mis-wirings
@pytest.fixture
def wiring(by_hand) -> dict:
    """What AddImitation is given on the iCub station, in a builder of its own (nothing
    simulated)."""
    scenario = by_hand["scenario"]
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(scenario))
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario)
    return {
        "builder": builder,
        "station": station,
        "senses": senses,
        "scenario": scenario,
        "dataset": by_hand["dataset"],
        "demonstration": by_hand["demonstration"],
    }


def _add_imitation(w, **changes):
    scenario, station, senses = w["scenario"], w["station"], w["senses"]
    norm = dm.ModalityNormalisation(scenario)["proprioception"]
    kwargs = dict(
        builder=w["builder"],
        dataset=w["dataset"],
        demonstration=w["demonstration"],
        modality_ports=senses.modality_ports(),
        validity_ports=senses.validity_ports(),
        velocity_input=station.GetInputPort("icub.velocity"),
        settings=copy.deepcopy(scenario.imitation),
        joint_names=norm["joint_names"],
        start_proprioception=dm.start_proprioception(scenario),
        extra_inputs={"hearing": station.GetOutputPort("keyboard.notes_sounding")},
    )
    kwargs.update(changes)
    return dm.AddImitation(**kwargs)


def _one_line(excinfo) -> str:
    message = str(excinfo.value)
    assert len(message.splitlines()) == 1, message
    return message


def test_the_wiring_on_the_station_is_accepted_as_the_pipeline_gives_it(wiring):
    dut = _add_imitation(wiring)
    assert dut.lookahead.references_s > wiring["scenario"].imitation.period  # the variant's learned lead


def test_a_start_posture_in_degrees_or_of_three_values_is_refused_in_one_line(wiring):
    degrees = arm_start_deg(wiring["scenario"])
    with pytest.raises(ConfigError, match=r"^start_proprioception: expected the posture normalised to \[0, 1\]") as e:
        _add_imitation(wiring, start_proprioception=degrees)
    assert "not degrees" in _one_line(e)
    with pytest.raises(ConfigError, match=r"^start_proprioception: expected 7 values .* got 3$") as e:
        _add_imitation(wiring, start_proprioception=[0.5, 0.5, 0.5])
    _one_line(e)


def test_hearing_wired_to_the_joint_positions_is_refused_in_one_line(wiring):
    joints = wiring["station"].GetOutputPort("icub.position_measured")
    with pytest.raises(ConfigError, match=r"^extra_inputs\['hearing'\]: expected a 13-vector .* got a 7-vector$") as e:
        _add_imitation(wiring, extra_inputs={"hearing": joints})
    _one_line(e)


def test_a_misspelt_modality_beside_valid_ones_is_refused_listing_the_known_ones(wiring):
    settings = copy.deepcopy(wiring["scenario"].imitation)
    settings.modalities = [*settings.modalities, "vison"]
    with pytest.raises(ConfigError, match=r"^settings.modalities: \['vison'\] not known; the known ones are \[") as e:
        _add_imitation(wiring, settings=settings)
    assert "'vision'" in _one_line(e)


def test_the_settings_are_validated_where_the_wiring_happens(wiring):
    settings = copy.deepcopy(wiring["scenario"].imitation)
    settings.period = -0.2
    with pytest.raises(ConfigError, match=r"^settings.period: expected > 0 s, got -0.2$") as e:
        _add_imitation(wiring, settings=settings)
    _one_line(e)


def test_a_bad_press_pace_is_refused_at_a_tempo_before_the_tuning_could_hide_it(wiring):
    """At a tempo AddImitation raises the press's pace to the teacher's; the settings as given
    are validated first (a negative descent once came out tuned to the teacher's 123 mm/s)."""
    import dataclasses

    settings = copy.deepcopy(wiring["scenario"].imitation)
    settings.search.press.descent_mm_s = -5.0
    at_tempo = dataclasses.replace(wiring["demonstration"], tempo_bpm=60.0, teacher=None)
    with pytest.raises(ConfigError, match=r"^settings.search.press.descent_mm_s: expected") as e:
        _add_imitation(wiring, settings=settings, demonstration=at_tempo)
    _one_line(e)


def test_a_port_of_the_wrong_size_or_a_name_nothing_reads_is_refused_in_one_line(wiring):
    senses, station = wiring["senses"], wiring["station"]
    ports = senses.modality_ports()
    wrong = {**ports, "fingertip": ports["proprioception"]}
    with pytest.raises(ConfigError, match=r"^modality_ports\['fingertip'\]: expected a 2-vector .* got a 7-vector$"):
        _add_imitation(wiring, modality_ports=wrong)
    valid = {**senses.validity_ports(), "vison": senses.validity_ports()["vision"]}
    with pytest.raises(ConfigError, match=r"^validity_ports: \['vison'\] are not modalities; the modalities are \["):
        _add_imitation(wiring, validity_ports=valid)
    extra = {"hearing": station.GetOutputPort("keyboard.notes_sounding"), "heering": ports["touch"]}
    with pytest.raises(ConfigError, match=r"^extra_inputs: \['heering'\] are not inputs of the controller; its inputs"):
        _add_imitation(wiring, extra_inputs=extra)
    with pytest.raises(ConfigError, match=r"^references: \['vison'\] are not imitated; the imitated rows are \["):
        _add_imitation(wiring, references={"vison": ports["vision"]})
    with pytest.raises(ConfigError, match=r"^velocity_range: expected \(vmin, vmax\), 7 values each in rad/s"):
        _add_imitation(wiring, velocity_range=([0.0] * 3, [1.0] * 3))
    with pytest.raises(ConfigError, match=r"^velocity_input: expected a 7-vector"):
        _add_imitation(wiring, velocity_input=station.GetInputPort("icub.command_timestamp"))
    # The ports of a station that is not in the builder wired to (Drake's refusal is a paragraph).
    outside = r"^modality_ports\['proprioception'\]: 'proprioception' is on 'proprioception', a system not in this"
    with pytest.raises(ConfigError, match=outside) as e:
        _add_imitation(wiring, builder=DiagramBuilder())  # a fresh builder, the senses of another
    _one_line(e)
    other = DiagramBuilder()
    elsewhere = dm.AddSenses(
        builder=other,
        station=other.AddNamedSystem("station", dm.MakeStation(wiring["scenario"])),
        scenario=wiring["scenario"],
        prefix="other",
    )
    outside = r"^modality_ports\['proprioception'\]: 'proprioception' is on 'other.proprioception', a system not in"
    with pytest.raises(ConfigError, match=outside):
        _add_imitation(wiring, modality_ports=elsewhere.modality_ports())
    # Another builder's station of the same name: the system itself is compared, not its name.
    outside = r"^velocity_input: 'icub.velocity' is on 'station', a system not in this builder$"
    with pytest.raises(ConfigError, match=outside) as e:
        _add_imitation(wiring, velocity_input=other.GetSubsystemByName("station").GetInputPort("icub.velocity"))
    _one_line(e)


def test_senses_or_a_station_of_another_builder_are_refused_in_one_line_before_anything_is_added(wiring):
    """Another builder's systems of the same names (``station``, ``hand_tracker``, ...): refused
    where they enter, and the builder is left as it was."""
    scenario, dataset, demonstration = wiring["scenario"], wiring["dataset"], wiring["demonstration"]
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(scenario))
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario)
    before = len(builder.GetSystems())
    theirs, their_station = wiring["senses"], wiring["station"]
    segment = dm.babbling_segment(scenario, 6)
    imitation = functools.partial(
        dm.AddPianoImitation, builder=builder, scenario=scenario, dataset=dataset, demonstration=demonstration
    )
    attempts = [
        (
            r"^station: 'station' is not in this builder",
            lambda: dm.AddSenses(builder=builder, station=their_station, scenario=scenario, prefix="two"),
        ),
        (
            r"^senses.hand_tracker: 'hand_tracker' is not in this builder",
            lambda: imitation(station=station, senses=theirs),
        ),
        (
            r"^station: 'station' is not in this builder \(",
            lambda: imitation(station=their_station, senses=senses),
        ),
        (
            r"^senses.hand_tracker: 'hand_tracker' is not in this builder",
            lambda: dm.AddPianoExploration(
                builder=builder,
                station=station,
                senses=theirs,
                scenario=segment.scenario,
                primitives=segment.primitives,
            ),
        ),
        (
            r"^modality_ports\['proprioception'\]: 'proprioception' is on 'proprioception', a system not",
            lambda: _add_imitation({**wiring, "builder": builder, "station": station}),
        ),
    ]
    for message, attempt in attempts:
        with pytest.raises(ConfigError, match=message) as e:
            attempt()
        _one_line(e)
        assert len(builder.GetSystems()) == before, message
    teacher = dm.teacher_scenario(scenario)
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(teacher, teacher=True))
    with pytest.raises(ConfigError, match=r"^senses.hand_tracker: 'hand_tracker' is not in this builder") as e:
        dm.AddDemonstration(builder=builder, station=station, senses=theirs, scenario=teacher)
    _one_line(e)
    assert len(builder.GetSystems()) == 1


def test_a_station_built_without_the_brakes_the_imitation_asks_for_is_refused(wiring):
    scenario = copy.deepcopy(wiring["scenario"])
    scenario.imitation.lock_constrained_joints = True
    expected = r"^station: brakes \[\], the scenario's imitation expects \['shoulder_yaw'\]"
    with pytest.raises(ConfigError, match=expected):
        dm.AddPianoImitation(
            builder=DiagramBuilder(),
            station=wiring["station"],
            senses=wiring["senses"],
            scenario=scenario,
            dataset=wiring["dataset"],
            demonstration=wiring["demonstration"],
        )


def test_a_station_of_another_trial_camera_or_keyboard_than_the_imitation_s_is_refused_in_one_line(wiring):
    """The station's scenario and the imitation's agree on the trial (the seed, the noise), the
    plant, the arm, the keyboard and the eye: a station of seed 1 under an imitation of seed 7
    is refused naming the field."""
    scenario = wiring["scenario"]
    changes = {
        "random_seed = 1, the imitation's is 7": lambda s: setattr(s, "random_seed", 1),
        "eye.camera.focal.x = 200.0, the imitation's is 219.057": lambda s: setattr(s.eye.camera.focal, "x", 200.0),
        "keyboard.x = -0.2, the imitation's is -0.22": lambda s: setattr(s.keyboard, "x", -0.2),
    }
    for message, change in changes.items():
        built_from = copy.deepcopy(scenario)
        change(built_from)
        imitating = copy.deepcopy(scenario)
        imitating.random_seed = 7 if built_from.random_seed == 1 else scenario.random_seed
        builder = DiagramBuilder()
        station = builder.AddNamedSystem("station", dm.MakeStation(built_from))
        senses = dm.AddSenses(builder=builder, station=station, scenario=imitating)
        before = len(builder.GetSystems())
        with pytest.raises(
            ConfigError, match=rf"^station: built from a scenario with {re.escape(message)} \(build"
        ) as e:
            _imitation(builder, station, senses, imitating, wiring)
        _one_line(e)
        assert len(builder.GetSystems()) == before


def test_a_dataset_of_another_robot_is_refused_before_wiring(wiring):
    dataset = copy.deepcopy(wiring["dataset"])
    dataset.joint_names = [f"j{k}" for k in range(7)]
    with pytest.raises(DatasetError, match=r"^joint_names: expected the iCub arm's"):
        dm.AddPianoImitation(
            builder=DiagramBuilder(),
            station=wiring["station"],
            senses=wiring["senses"],
            scenario=wiring["scenario"],
            dataset=dataset,
            demonstration=wiring["demonstration"],
        )


def test_exploration_and_demonstration_are_refused_a_modality_or_a_station_they_cannot_use(wiring):
    segment = dm.babbling_segment(wiring["scenario"], 6)
    with pytest.raises(ConfigError, match=r"^modalities: unknown \['vison'\], the station senses \["):
        dm.AddPianoExploration(
            builder=DiagramBuilder(),
            station=wiring["station"],
            senses=wiring["senses"],
            scenario=segment.scenario,
            primitives=segment.primitives,
            modalities=["proprioception", "vison"],
        )
    with pytest.raises(ConfigError, match=r"^station: expected the teacher's hand in it"):
        dm.AddDemonstration(
            builder=DiagramBuilder(), station=wiring["station"], senses=wiring["senses"], scenario=wiring["scenario"]
        )
    with pytest.raises(ConfigError, match=r"^k: expected a segment in \[0, 1\) of the babbling of 6, got 1$"):
        dm.babbling_segment(wiring["scenario"], 6, 1)


class _StillTracker(LeafSystem):
    """One's own tracker: the hand always at the image's centre (for the swap point)."""

    def __init__(self, with_valid: bool = True):
        super().__init__()
        self.DeclareAbstractInputPort("color_image", Value(ImageRgba8U()))
        self.DeclareVectorOutputPort("hand_position", 2, lambda context, out: out.SetFromVector([0.5, 0.5]))
        if with_valid:
            self.DeclareVectorOutputPort("valid", 1, lambda context, out: out.SetFromVector([1.0]))


def test_one_s_own_tracker_swaps_in_and_one_without_its_ports_is_refused(wiring):
    scenario = wiring["scenario"]
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(scenario))
    own = _StillTracker()
    senses = dm.AddSenses(builder=builder, station=station, scenario=scenario, hand_tracker=own)
    assert senses.hand_tracker is own and "orientation" not in senses.modality_ports()
    context = _simulate(builder, 0.3)
    assert np.array_equal(senses.modality_ports()["vision"].Eval(own.GetMyContextFromRoot(context)), [0.5, 0.5])
    with pytest.raises(ConfigError, match=r"^hand_tracker: expected an output port 'valid' of size 1") as e:
        dm.AddSenses(builder=DiagramBuilder(), station=station, scenario=scenario, hand_tracker=_StillTracker(False))
    _one_line(e)


def test_one_s_own_tracker_without_orientation_babbles_what_it_senses_and_is_refused_orientation():
    """``hand_orientation`` is optional for one's own tracker: the babbling's default modalities
    are those the senses sense; orientation asked for by name is one line naming the output."""
    scenario = dm.Scenario()
    scenario.exploration.duration = 0.4  # one short primitive
    segment = dm.babbling_segment(scenario, 1)
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", dm.MakeStation(segment.scenario))
    senses = dm.AddSenses(builder=builder, station=station, scenario=segment.scenario, hand_tracker=_StillTracker())
    added = len(builder.GetSystems())
    with pytest.raises(ConfigError, match=r"^modalities: 'orientation' needs the hand tracker's output 'hand_orientat"):
        dm.AddPianoExploration(
            builder=builder,
            station=station,
            senses=senses,
            scenario=segment.scenario,
            primitives=segment.primitives,
            modalities=["vision", "orientation"],
        )
    assert len(builder.GetSystems()) == added  # refused before anything is added
    babbling = dm.AddPianoExploration(
        builder=builder, station=station, senses=senses, scenario=segment.scenario, primitives=segment.primitives
    )
    context = _simulate(builder, segment.primitives.end_time + babbling.send_period)
    dataset = dm.ReadExplorationRun(babbling, context, segment.scenario, provenance=segment.provenance).dataset
    assert dataset.modalities == [m for m in dm.ICUB_MODALITIES if m != "orientation"]
    assert dataset.blocks["vision"].shape == (2, 1)  # the still tracker's centre, one column


def test_a_camera_whose_size_breaks_its_intrinsics_is_a_scenario_error_naming_the_field():
    with pytest.raises(ScenarioError, match=r"^eye.camera.center_x: expected in \(0, camera.width = 160\) px") as e:
        dm.LoadScenario(data="eye: {camera: {width: 160}}")
    _one_line(e)
    with pytest.raises(ScenarioError, match=r"^eye.camera.center_y: expected in \(0, camera.height = 100\) px"):
        dm.LoadScenario(data="eye: {camera: {height: 100}}")


def test_import_drake_mmimit_gives_the_public_api_with_its_docstring():
    assert "Zambelli & Demiris" in dm.__doc__ and "AddPianoImitation" in dm.__doc__
    for name in ("MakeStation", "AddSenses", "AddExploration", "AddImitation", "AddDemonstration"):
        assert name in dm.__all__ and callable(getattr(dm, name))
    assert dm.SensorimotorDataset.__name__ == "SensorimotorDataset"
    assert dm.strict_score.__module__ == "drake_mmimit.score"
    with pytest.raises(AttributeError, match="the public API is"):
        dm.AddImitaton  # noqa: B018
    # The API is imported on first use: a pure core still loads no pydrake.
    code = "import sys, drake_mmimit, drake_mmimit.score; assert 'pydrake' not in sys.modules, 'pydrake loaded'"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-500:]


def test_the_public_names_are_exported_and_typed():
    """What the Add* functions return and the errors they raise are in ``dm``; ``dir(dm)`` is the
    API (no helper of the package's own file); the package is typed (PEP 561) and the public
    Add*/Read* functions annotate every parameter."""
    for name in ("Senses", "TRACKER_OUTPUTS", "PianoImitation", "Imitation", "Exploration", "StationScenario"):
        assert name in dm.__all__ and getattr(dm, name) is not None, name
    for error in ("InputError", "ConfigError", "ScenarioError", "DatasetError", "InputFileError", "OutputPathError"):
        assert issubclass(getattr(dm, error), ValueError), error
    assert dm.ConfigError is ConfigError and dm.TRACKER_OUTPUTS == {"hand_position": 2, "valid": 1}
    assert [n for n in dir(dm) if not n.startswith("__")] == sorted(dm.__all__)
    assert (ROOT / "drake_mmimit" / "py.typed").is_file()
    for name in dm.__all__:
        if name.startswith(("Add", "Read")) and callable(getattr(dm, name)):
            function = getattr(dm, name)
            hints = typing.get_type_hints(function)
            assert [p for p in inspect.signature(function).parameters if p not in hints] == [], name


def test_every_python_snippet_of_the_readme_and_docs_runs_as_written(by_hand):
    """Each ```python block of README.md and docs/*.md in a fresh namespace (the hand-wired piano
    ran in ``by_hand``), none skipped."""
    snippets = {page.relative_to(ROOT).as_posix(): python_snippets(page) for page in PAGES}
    assert len(snippets["README.md"]) >= 2 and any(c.startswith(BY_HAND) for c in snippets["README.md"])
    assert snippets["docs/method.md"], "the senses' snippet"
    for page in PAGES:
        for code in python_snippets(page):
            if not (page == README and code.startswith(BY_HAND)):
                _run(code, page)
    assert by_hand["summary"]["verdict"] == by_hand["result"].summary()["verdict"]
