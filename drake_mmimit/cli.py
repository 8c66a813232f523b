"""The drake-mmimit command: multimodal imitation with self-learned sensorimotor
representations (Zambelli & Demiris, IROS 2016) on Drake."""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.geometry import Meshcat

from drake_mmimit.bounds import (
    MAX_PIECE_S,
    MAX_PRIMITIVE_S,
    MAX_PRIMITIVES,
    MAX_REPETITIONS,
    MAX_TEMPO_BPM,
    MAX_WORKERS,
)
from drake_mmimit.errors import ConfigError, InputError
from drake_mmimit.experiments.inference import inference_line, inference_scenario, run_inference
from drake_mmimit.experiments.primitives import DEFAULT_NS, learning_curve_table, run_learning_curve
from drake_mmimit.experiments.report import write_report
from drake_mmimit.experiments.success import run_success, success_line
from drake_mmimit.experiments.sweep import MakeExecutor
from drake_mmimit.experiments.table1 import run_table1, table_markdown
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import check_output_dir, removed_if_refused
from drake_mmimit.melody import MELODIES, parse_melody
from drake_mmimit.music import LINES, read_midi_piece
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import run_exploration, write_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.pipelines.imitation_files import write_imitation
from drake_mmimit.pipelines.imitation_result import report_lines
from drake_mmimit.pipelines.piano import needs_babbling, piano
from drake_mmimit.pipelines.scene import run_scene
from drake_mmimit.plumbing import package_version
from drake_mmimit.scenario import LoadScenario, Scenario, ValidateScenario
from drake_mmimit.settings import VARIANT_NAMES, Variant


def _scenario(path: str | None) -> Scenario:
    return LoadScenario(filename=path) if path else Scenario()


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _at_most(parse: Callable[[str], float], bound: float, unit: str, why: str) -> Callable[[str], float]:
    """An option type: ``parse`` and at most ``bound`` (a value that would take
    hours is refused where it enters, in one line naming the option and the bound)."""

    def checked(text: str):
        value = parse(text)
        if value > bound:
            raise argparse.ArgumentTypeError(f"expected at most {bound:g} {unit} ({why}), got {text!r}")
        return value

    return checked


def _tempo(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected beats a minute in (0, {MAX_TEMPO_BPM:g}], got {text!r}") from None
    if not (math.isfinite(value) and 0 < value <= MAX_TEMPO_BPM):
        raise argparse.ArgumentTypeError(f"expected beats a minute in (0, {MAX_TEMPO_BPM:g}], got {text!r}")
    return value


_seconds = _at_most(_positive_float, MAX_PIECE_S, "s", "a run that long takes about as long again here")
_primitives = _at_most(_positive_int, MAX_PRIMITIVES, "primitives", "about an hour of babbling here")
_repetitions = _at_most(_positive_int, MAX_REPETITIONS, "repetitions", "each babbles and imitates anew")
_workers = _at_most(_positive_int, MAX_WORKERS, "processes", "the machine's cores are far fewer")


def _live_meshcat(args) -> Meshcat | None:
    if not args.meshcat:
        return None
    meshcat = Meshcat()
    print(f"Meshcat (live view while the run lasts): {meshcat.web_url()}")
    return meshcat


def _print_files(summary: dict) -> None:
    """Each file a command wrote (its summary's ``files``), a line each."""
    for path in summary["files"].values():
        print(f"wrote {path}")


def _cmd_scene(args) -> int:
    scenario = _scenario(args.scenario)
    summary = run_scene(scenario, args.seconds, args.out, meshcat=_live_meshcat(args))
    print(
        f"simulated {summary['simulated_seconds']:.2f} s in {summary['wall_seconds']:.2f} s wall "
        f"(realtime factor {summary['realtime_factor']:.2f})"
    )
    print(f"notes played: {' '.join(summary['notes_played']) or '(none)'}")
    print(
        f"hand tracked in {100 * summary['tracked_hand_valid_fraction']:.0f}% of camera ticks, "
        f"touch on {100 * summary['touch_fraction']:.0f}% of the time"
    )
    _print_files(summary)
    return 0


def _cmd_explore(args) -> int:
    scenario = _scenario(args.scenario)
    if args.seed is not None:
        scenario.random_seed = args.seed
    if args.duration is not None:
        scenario.exploration.duration = args.duration
    ValidateScenario(scenario)
    run = run_exploration(scenario, args.primitives, meshcat=_live_meshcat(args))
    summary = write_exploration(run, args.out)
    print(
        f"babbled {summary['n_primitives']} primitives of d = {summary['duration']:g} s "
        f"(seed {summary['seed']}): {summary['simulated_seconds']:.1f} s simulated in "
        f"{summary['wall_seconds']:.1f} s wall"
    )
    print(
        f"valid columns {summary['valid_columns']}/{summary['n_primitives']}; "
        f"primitives whose first half changed touch: {summary['primitives_changing_touch']} "
        f"(touch switched on or off {summary['touch_transitions_in_log']} times in the log); "
        f"mean |dS_V| {summary['mean_abs_vision_displacement_px']:.2f} px; "
        f"hand tracked {100 * summary['tracker_valid_fraction']:.1f}% of ticks; "
        f"within joint limits: {summary['within_joint_limits']}"
    )
    _print_files(summary)
    return 0


def _apply_imitation_options(scenario: Scenario, args) -> None:
    if getattr(args, "controller", None):
        scenario.imitation.controller = args.controller
    if args.variant is not None:
        Variant(args.variant).apply(scenario.imitation)
    if args.radius is not None:
        scenario.imitation.search.neighbours.radius = args.radius
    if getattr(args, "lock_joint", False):
        scenario.imitation.lock_constrained_joints = True
    if getattr(args, "dead_skin", False):
        scenario.imitation.dead_skin = True
        scenario.imitation.infer_touch = True
    if getattr(args, "deaf", False):
        scenario.imitation.deaf = True
    if getattr(args, "blind", None) is not None:
        scenario.imitation.blind_s = args.blind
    if getattr(args, "learn", None) is not None:
        scenario.imitation.learning.enabled = args.learn == "on"


def _print_imitation(summary: dict) -> None:
    """The strict verdict first (the right key at the right moment, nothing else), then the
    rest of the run's figures (:func:`~drake_mmimit.pipelines.imitation_result.report_lines`)
    and the files it wrote."""
    for line in report_lines(summary):
        print(line)
    _print_files(summary)


def _apply_melody(scenario: Scenario, args) -> None:
    """``--melody`` or ``--midi``, and ``--tempo``: the teacher plays the piece (a shipped
    name, notes, or a MIDI file's line, read as ``--line`` says, at its own tempo map; at
    ``--tempo`` throughout when given), recorded for as long as its path
    takes (N_target grows with it); refused in one line before anything runs."""
    melody, midi, tempo = (getattr(args, name, None) for name in ("melody", "midi", "tempo"))
    if melody is not None and midi is not None:
        raise ConfigError("--melody, --midi: expected one of them (the piece the teacher plays), got both")
    demo = scenario.demonstration
    if midi is not None:
        piece = read_midi_piece(midi, args.midi_track, args.transpose_octaves, args.line)
        print(f"the piece: {piece.describe()}" + (f", played at --tempo {tempo:g} throughout" if tempo else ""))
        demo.keys, demo.tempo_bpm, demo.tempo_changes, demo.points = piece.tokens, piece.tempo_bpm, [], 0
        if tempo is None:
            demo.tempo_changes = piece.tempo_changes
    elif melody is not None:
        notes = parse_melody(melody, "--melody", "beats" if tempo else "seconds")
        demo.keys, demo.points = [n.text() for n in notes], 0
    if tempo is not None:
        demo.tempo_bpm, demo.points = tempo, 0


def _cmd_demonstrate(args) -> int:
    scenario = _scenario(args.scenario)
    _apply_melody(scenario, args)
    ValidateScenario(scenario)
    run = run_demonstration(scenario, meshcat=_live_meshcat(args))
    summary = write_demonstration(run, args.out)
    print(
        f"the teacher played {' '.join(summary['notes'])}: {summary['points']} points at {summary['rate_hz']:g} Hz, "
        f"touch on in {summary['touch_samples_on']}, hand travel {summary['image_travel_px']} px in the image"
    )
    _print_files(summary)
    return 0


def _cmd_imitate(args) -> int:
    scenario = _scenario(args.scenario)
    _apply_imitation_options(scenario, args)
    ValidateScenario(scenario)
    if args.dataset is None and needs_babbling(scenario):
        raise ConfigError("--dataset: expected a dataset.npz for the range-search controller (or --controller diffik)")
    dataset = SensorimotorDataset.load(args.dataset) if args.dataset else None
    demonstration = Demonstration.load(args.demonstration)
    result = imitate(dataset, demonstration, scenario, meshcat=_live_meshcat(args))
    _print_imitation(write_imitation(result, args.out))
    return 0


def _cmd_piano(args) -> int:
    scenario = _scenario(args.scenario)
    if args.seed is not None:
        scenario.random_seed = args.seed
    _apply_imitation_options(scenario, args)
    _apply_melody(scenario, args)
    ValidateScenario(scenario)
    started = time.perf_counter()
    # Files given on the command line are read before any simulation runs.
    summary = piano(
        scenario,
        args.out,
        primitives=args.primitives,
        dataset=SensorimotorDataset.load(args.dataset) if args.dataset else None,
        demonstration=Demonstration.load(args.demonstration) if args.demonstration else None,
        workers=args.workers,
        make_executor=MakeExecutor,
        meshcat=_live_meshcat(args),
        variant=args.variant,
    )
    _print_imitation(summary)
    print(f"piano took {time.perf_counter() - started:.0f} s wall in all")
    return 0


def _experiment_scenario(args) -> Scenario:
    scenario = _scenario(args.scenario)
    if args.seed is not None:
        scenario.random_seed = args.seed
    _apply_imitation_options(scenario, args)
    if getattr(args, "demonstration_per_repetition", False):
        scenario.demonstration.vary = True
    ValidateScenario(scenario)
    return scenario


def _run_experiment(args, run, scenario: Scenario, describe, **kwargs) -> int:
    """Runs ``run`` (one of the experiments) on the executor the arguments ask for, prints
    what ``describe(summary)`` says, the files written and the wall time."""
    started = time.perf_counter()
    with MakeExecutor(args.workers, args.dask) as executor:
        summary = run(
            scenario,
            repetitions=args.repetitions,
            out=args.out,
            executor=executor,
            datasets=args.datasets,
            demonstration=args.demonstration,
            **kwargs,
        )
    print(describe(summary))
    _print_files(summary)
    print(f"experiment took {time.perf_counter() - started:.0f} s wall")
    return 0


def _cmd_experiment_success(args) -> int:
    return _run_experiment(args, run_success, _experiment_scenario(args), success_line, primitives=args.primitives)


def _cmd_experiment_table1(args) -> int:
    return _run_experiment(
        args,
        run_table1,
        _experiment_scenario(args),
        lambda s: table_markdown(s["rows"], s["variant"]),
        variant=args.variant or "paper",
    )


def _cmd_experiment_inference(args) -> int:
    scenario = inference_scenario(_experiment_scenario(args), key=args.key, hold_s=args.hold)
    ValidateScenario(scenario)
    return _run_experiment(args, run_inference, scenario, inference_line, primitives=args.primitives)


def _cmd_experiment_primitives(args) -> int:
    describe = lambda s: learning_curve_table(s["rows"])  # noqa: E731
    return _run_experiment(args, run_learning_curve, _experiment_scenario(args), describe, Ns=args.primitives)


def _cmd_experiment_report(args) -> int:
    report = write_report(args.out)
    print(report["text"])
    _print_files(report)
    return 0


def _cmd_bench(args) -> int:
    root = Path(__file__).resolve().parent.parent
    if not (root / "benchmarks" / "__main__.py").is_file():
        raise ConfigError(
            f"bench: needs the source tree's benchmarks/ folder (not found beside {root / 'drake_mmimit'})"
        )
    command = [sys.executable, "-m", "benchmarks", "--out", str(Path(args.out).resolve())]
    if args.only:
        command += ["--only", *args.only]
    return subprocess.call(command, cwd=root)


# ---------------------------------------------------------------------------- the options
def _option(*flags: str, **kwargs) -> tuple[tuple[str, ...], dict]:
    return flags, kwargs


OUT = _option("--out", required=True, help="output folder (created if needed)")
SCENARIO = _option("--scenario", default=None, help="scenario YAML (default: the built-in scenario)")
MESHCAT = _option("--meshcat", action="store_true", help="also serve a live Meshcat view on localhost")
COMMON = [OUT, SCENARIO, MESHCAT]
MELODY = [
    _option(
        "--melody",
        default=None,
        help=f"what the teacher plays: notes of the octave C4-C5 (black keys with #), each with an optional "
        f"':value' (seconds of hold, default demonstration.hold_s, 3 s; in beats with --tempo, default 1), R for "
        f'a rest, e.g. "E4 D4 C4 D4 E4 E4 E4:2"; or a shipped melody: {", ".join(sorted(MELODIES))} '
        "(default: the scenario's keys)",
    ),
    _option(
        "--tempo",
        type=_tempo,
        default=None,
        help="play the piece at this many beats a minute, its values in beats, each note pressed on its beat "
        "(default: the paper's slow task, values in seconds; with --midi, the file's tempo)",
    ),
    _option(
        "--midi",
        default=None,
        help="a MIDI file (.mid) whose line in the octave C4-C5 the teacher plays (read as --line says), "
        "following the file's tempo map",
    ),
    _option(
        "--line",
        choices=LINES,
        default="strict",
        help="with --midi: which line of the track: strict, one note at a time (a chord is refused); top, the "
        "highest note sounding at each onset (a piano part's melody over its accompaniment); bottom, the lowest "
        "(default: strict)",
    ),
    _option(
        "--midi-track",
        type=int,
        default=None,
        help="with --midi: which of its tracks holding notes (0, 1, ...; default: the only one)",
    ),
    _option(
        "--transpose-octaves",
        type=int,
        default=0,
        help="with --midi: move every note this many octaves up (negative: down) to fit the octave",
    ),
]
SEED = _option("--seed", type=int, default=None, help="the scenario's random_seed; default: scenario's")
PRIMITIVES = _option("--primitives", type=_primitives, default=50, help="N, primitives per exploration")
CONTROLLER = _option(
    "--controller",
    choices=("range_search", "diffik"),
    default=None,
    help="who plays: the range search over what babbling learned (the paper's method), or the model-based "
    "baseline, Drake's DifferentialInverseKinematics aimed with the same visual quantity as the run "
    "(default: the scenario's imitation.controller, range_search)",
)
IMITATION = [
    CONTROLLER,
    _option("--variant", choices=VARIANT_NAMES, default=None, help="solver variant (default: the scenario's)"),
    _option("--radius", type=_positive_float, default=None, help="range-search radius r (default: the variant's)"),
    _option("--lock-joint", action="store_true", help="also brake the held joint physically"),
    _option(
        "--dead-skin",
        action="store_true",
        help="the skin is dead: the controller uses touch inferred from the senses left (paper II-C)",
    ),
    _option("--deaf", action="store_true", help="nothing heard: the press is made on touch alone"),
    _option(
        "--blind",
        type=_positive_float,
        default=None,
        metavar="SECONDS",
        help="the eye blind from SECONDS before to SECONDS after each teacher key-down, the fingertip inferred "
        "from proprioception there (e.g. 0.5)",
    ),
    _option(
        "--learn",
        choices=("on", "off"),
        default=None,
        help="learning while playing (paper III-B): stuck or void, babble a few small primitives and add "
        "their columns (default: the scenario's imitation.learning.enabled, off)",
    ),
]
#: The experiments that take no imitation options still read them (as their defaults).
NO_IMITATION_OPTIONS = {
    "controller": None,
    "variant": None,
    "radius": None,
    "lock_joint": False,
    "dead_skin": False,
    "deaf": False,
    "blind": None,
    "learn": None,
}


def _experiment_options(repetitions: int) -> list:
    return [
        _option("--out", required=True, help="output folder (created if needed; rerun to resume)"),
        SCENARIO,
        _option("--repetitions", type=_repetitions, default=repetitions, help="repetitions (seeds)"),
        _option("--seed", type=int, default=None, help="the first repetition's seed; default: scenario's"),
        _option("--workers", type=_workers, default=1, help="local worker processes"),
        _option("--dask", default=None, help="a Dask scheduler address (tcp://host:port) to run on instead"),
        _option(
            "--datasets",
            default=None,
            help="folder of cached explorations, shared between experiments (default: OUT/datasets)",
        ),
        _option("--demonstration", default=None, help="a demonstration.npz (default: simulated once in OUT)"),
        _option(
            "--demonstration-per-repetition",
            action="store_true",
            help="each repetition records its own demonstration, the teacher's path and timing varied within "
            "demonstration.timing_jitter and target_jitter_m, tracked afresh (default: one, shared)",
        ),
    ]


@dataclass
class Command:
    """One (sub)command of the CLI: its name, help, description, options and handler; a
    command with ``children`` is a group of subcommands (``experiment``)."""

    name: str
    help: str
    description: str
    options: list = field(default_factory=list)
    func: Callable | None = None
    defaults: dict = field(default_factory=dict)
    children: list[Command] = field(default_factory=list)
    dest: str = "command"


EXPERIMENTS = [
    Command(
        "success",
        "the two-key task repeated (paper III-A: 45/50)",
        "The two-key task repeated R times, each with a new exploration (and new sensor noise, if the scenario "
        "has any): note-accurate runs / R first (each teacher press sounds its key once, nothing else), then the "
        "paper's lenient successes / R, each with a 95% Wilson interval.\nWrites success.json, success.csv, "
        "success.md, "
        "fig5_repetitions.png and fig4_visual_trajectories_seed<k>_n<N>.png (the first seed's babbling).",
        [
            *_experiment_options(50),
            PRIMITIVES,
            *IMITATION,
        ],
        _cmd_experiment_success,
    ),
    Command(
        "table1",
        "Table I: the effect of r and N (paper III-B)",
        "Table I: r in {0.05, 0.1, 0.25, 0.3, 0.35} at N = 50 and N in {20, 50} at r = 0.3, over repetitions, as "
        "median [25th; 75th percentile] per modality beside the paper's values.\nWrites table1.csv, table1.md, "
        "table1.png, table1.json and fig5_repetitions.png (N = 20 against N = 50).",
        [*_experiment_options(10), _option("--variant", choices=VARIANT_NAMES, default="paper", help="the variant")],
        _cmd_experiment_table1,
        {k: v for k, v in NO_IMITATION_OPTIONS.items() if k != "variant"},
    ),
    Command(
        "inference",
        "one note held with the skin dead, touch inferred (paper III-C)",
        "One note held in constant contact, the touch sensors unavailable, the controller fed the touch inferred "
        "from proprioception: the percentage of control ticks with a touch error, executed and inferred (the "
        "paper: 14.8% and 4%).\nWrites inference.json, inference.csv and inference.md.",
        [
            *_experiment_options(10),
            PRIMITIVES,
            _option("--key", default="F4", help="the note held"),
            _option("--hold", type=_seconds, default=12.0, help="how long the teacher holds it (s)"),
        ],
        _cmd_experiment_inference,
        NO_IMITATION_OPTIONS,
    ),
    Command(
        "primitives",
        "the learning curve: success against N (beyond the paper)",
        "The two-key task for each N, with the same seeds at every N (each seed babbles once, max N primitives; "
        "each N uses the first N).\nWrites learning_curve.json, .csv, .md and .png.",
        [
            *_experiment_options(10),
            _option("--primitives", type=_primitives, nargs="+", default=list(DEFAULT_NS), help="the values of N"),
            *IMITATION,
        ],
        _cmd_experiment_primitives,
    ),
    Command(
        "report",
        "one results table from the experiments in a folder, beside the paper's numbers",
        "Read the summaries of the experiments in OUT's subfolders (success, table1, inference, learning curve) "
        "and write OUT/results.md and OUT/results.json.",
        [_option("--out", required=True, help="the folder holding the experiments' folders")],
        _cmd_experiment_report,
    ),
]

COMMANDS = [
    Command(
        "scene",
        "simulate the station at home with a scripted key press",
        "Simulate the iCub arm, keyboard and left eye at the home pose while the middle finger presses the key "
        "below it once.\nWrites eye.png (the eye's raw image), eye_tracked.png (with the tracked hand marked), "
        "hand_track.csv, scene.html (an offline Meshcat replay) and scene.json.",
        [_option("--seconds", type=_seconds, default=2.0, help="simulated time (s)"), *COMMON],
        _cmd_scene,
    ),
    Command(
        "explore",
        "babble actuation primitives and record S and A (paper II-A)",
        "Babble N random velocity primitives (paper Eq. 1) and record what each did to proprioception, vision "
        "and touch: S (Eq. 2-5) and A (Eq. 6).\nWrites dataset.npz, fig2_exploration.png, "
        "fig4_visual_trajectories.png and exploration.json.",
        [
            _option("--primitives", type=_primitives, required=True, help="N, the number of primitives"),
            _option(
                "--duration",
                type=_at_most(_positive_float, MAX_PRIMITIVE_S, "s", "a primitive is a few seconds"),
                default=None,
                help="d, each primitive's duration (s); default: scenario's",
            ),
            SEED,
            *COMMON,
        ],
        _cmd_explore,
    ),
    Command(
        "piano",
        "the paper's experiment: explore, watch the teacher play two notes, play them back",
        "The main job (paper III-A). The robot babbles N primitives (or loads a dataset), watches the teacher's "
        "hand play two notes in its eye (or loads a demonstration), then plays them back by range search over "
        "what it learned, with its shoulder yaw held.\nWrites exploration/ and demonstration/ folders, "
        "result.json, fig5_imitation.png, piano_roll.png, eye.mp4 and piano.html.",
        [
            *COMMON,
            _option("--primitives", type=_primitives, default=50, help="N, the number of babbling primitives"),
            SEED,
            _option("--dataset", default=None, help="a dataset.npz to use instead of exploring"),
            _option("--demonstration", default=None, help="a demonstration.npz to use instead of demonstrating"),
            *MELODY,
            _option(
                "--workers",
                type=_workers,
                default=2,
                help="processes for the demonstration beside the babbling and the babbling's segments "
                "(1: all in this one; the numbers are the same)",
            ),
            *IMITATION,
        ],
        _cmd_piano,
    ),
    Command(
        "demonstrate",
        "the teacher plays the scenario's two notes in front of the robot's eye",
        "Simulate the teacher's demonstration (paper III) and record it as the robot sees it.\n"
        "Writes demonstration.npz, demonstration_eye.mp4 and demonstration.json.",
        [*COMMON, *MELODY],
        _cmd_demonstrate,
    ),
    Command(
        "imitate",
        "play back a saved demonstration with a saved dataset",
        "Imitate (paper II-B) a demonstration.npz with a dataset.npz.\n"
        "Writes result.json, fig5_imitation.png, piano_roll.png, eye.mp4 and piano.html.",
        [
            _option(
                "--dataset",
                default=None,
                help="the dataset.npz (from explore or piano); needed by the range search, not by --controller diffik",
            ),
            _option("--demonstration", required=True, help="the demonstration.npz (from demonstrate)"),
            *COMMON,
            *IMITATION,
        ],
        _cmd_imitate,
    ),
    Command(
        "experiment",
        "the paper's experiments over repetitions (section III), resumable, on local workers or Dask",
        "Run one of the paper's experiments over repetitions, each with its own seed. Each repetition's result "
        "is written to OUT/trials as it finishes; rerunning the same command resumes.",
        children=EXPERIMENTS,
        dest="experiment",
    ),
    Command(
        "bench",
        "the speed benchmarks (python -m benchmarks): loop overhead, controller step, DiffIK, main job",
        "Run benchmarks/ from the source tree; writes OUT/<name>.json and OUT/benchmarks.md.",
        [
            _option("--out", required=True, help="output folder (created if needed)"),
            _option(
                "--only",
                nargs="+",
                choices=("controller", "diffik", "loop", "profile", "piano"),
                default=None,
                help="which benchmarks (default: all)",
            ),
        ],
        _cmd_bench,
    ),
]


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Shows each option's default (when it has one), keeps the descriptions' line breaks."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default not in (None, False, argparse.SUPPRESS) and "%(default)" not in text:
            text += " (default: %(default)s)"
        return text


def _add_commands(sub, commands: list[Command]) -> None:
    for command in commands:
        parser = sub.add_parser(
            command.name, help=command.help, description=command.description, formatter_class=_Formatter
        )
        for flags, kwargs in command.options:
            parser.add_argument(*flags, **kwargs)
        if command.children:
            _add_commands(
                parser.add_subparsers(dest=command.dest, required=True, metavar="EXPERIMENT"), command.children
            )
        else:
            parser.set_defaults(func=command.func, **command.defaults)


def build_parser() -> argparse.ArgumentParser:
    """The drake-mmimit parser, from the tables COMMANDS and EXPERIMENTS."""
    parser = argparse.ArgumentParser(prog="drake-mmimit", description=__doc__, formatter_class=_Formatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    _add_commands(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"), COMMANDS)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        # Bad input is refused where it enters, before any simulation runs, and a refused
        # run leaves nothing behind: the folder is checked, not made, and what a refused
        # run created is removed.
        check_output_dir(Path(args.out))
        with removed_if_refused(args.out, InputError):
            return args.func(args)
    except InputError as e:  # the project's own input errors: one line. Anything else is a bug.
        command = args.command + (f" {args.experiment}" if getattr(args, "experiment", None) else "")
        print(f"drake-mmimit {command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
