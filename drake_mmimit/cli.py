"""The drake-mmimit command: multimodal imitation with self-learned sensorimotor
representations (Zambelli & Demiris, IROS 2016) on Drake."""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from pydrake.geometry import Meshcat

from drake_mmimit.errors import InputError
from drake_mmimit.experiments.explore import run_exploration, write_exploration
from drake_mmimit.experiments.scene import run_scene
from drake_mmimit.io import ensure_output_dir
from drake_mmimit.scenario import LoadScenario, Scenario, ValidateScenario


def _version() -> str:
    try:
        return version("drake-mmimit")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown"


def _scenario(path: str | None) -> Scenario:
    return LoadScenario(filename=path) if path else Scenario()


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0:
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


def _live_meshcat(args) -> Meshcat | None:
    if not args.meshcat:
        return None
    meshcat = Meshcat()
    print(f"Meshcat (live view while the run lasts): {meshcat.web_url()}")
    return meshcat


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
    for path in summary["files"].values():
        print(f"wrote {path}")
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
    for path in summary["files"].values():
        print(f"wrote {path}")
    return 0


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows each option's default, keeps the descriptions' line breaks."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-mmimit", description=__doc__, formatter_class=_Formatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    scene = sub.add_parser(
        "scene",
        help="simulate the station at home with a scripted key press",
        description="Simulate the iCub arm, keyboard and left eye at the home pose while the middle finger "
        "presses the key below it once.\nWrites eye.png (the eye's raw image), eye_tracked.png (with the "
        "tracked hand marked), hand_track.csv, scene.html (an offline Meshcat replay) and scene.json.",
        formatter_class=_Formatter,
    )
    scene.add_argument("--seconds", type=_positive_float, default=2.0, help="simulated time (s)")
    scene.add_argument("--out", required=True, help="output folder (created if needed)")
    scene.add_argument("--scenario", default=None, help="scenario YAML (default: the built-in scenario)")
    scene.add_argument("--meshcat", action="store_true", help="also serve a live Meshcat view on localhost")
    scene.set_defaults(func=_cmd_scene)

    explore = sub.add_parser(
        "explore",
        help="babble actuation primitives and record S and A (paper II-A)",
        description="Babble N random velocity primitives (paper Eq. 1) and record what each did to "
        "proprioception, vision and touch: S (Eq. 2-5) and A (Eq. 6).\nWrites dataset.npz, "
        "fig2_exploration.png, fig4_visual_trajectories.png and exploration.json.",
        formatter_class=_Formatter,
    )
    explore.add_argument("--primitives", type=_positive_int, required=True, help="N, the number of primitives")
    explore.add_argument(
        "--duration", type=_positive_float, default=None, help="d, each primitive's duration (s); default: scenario's"
    )
    explore.add_argument("--seed", type=int, default=None, help="the scenario's random_seed; default: scenario's")
    explore.add_argument("--out", required=True, help="output folder (created if needed)")
    explore.add_argument("--scenario", default=None, help="scenario YAML (default: the built-in scenario)")
    explore.add_argument("--meshcat", action="store_true", help="also serve a live Meshcat view on localhost")
    explore.set_defaults(func=_cmd_explore)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        # Bad input is refused where it enters, before any simulation runs.
        ensure_output_dir(Path(args.out))
        return args.func(args)
    except InputError as e:  # the project's own input errors: one line. Anything else is a bug.
        print(f"drake-mmimit {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
