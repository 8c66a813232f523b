"""The ``drake-mmimit`` command."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _scenario(path: str | None):
    from drake_mmimit.station import LoadScenario, Scenario

    return LoadScenario(path) if path else Scenario()


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _cmd_scene(args) -> int:
    from drake_mmimit.experiments.scene import run_scene

    summary = run_scene(_scenario(args.scenario), args.seconds, args.out)
    print(
        f"simulated {summary['simulated_seconds']:.2f} s in {summary['wall_seconds']:.2f} s wall "
        f"(realtime factor {summary['realtime_factor']:.2f})"
    )
    print(f"notes played: {' '.join(summary['notes_played']) or '(none)'}")
    print(
        f"hand tracked in {100 * summary['tracked_hand_valid_fraction']:.0f}% of camera ticks, "
        f"touch on {100 * summary['touch_fraction']:.0f}% of the time"
    )
    for name in ("eye_image", "replay", "hand_track"):
        print(f"wrote {summary['files'][name]}")
    print(f"wrote {Path(args.out) / 'scene.json'}")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _cmd_explore(args) -> int:
    from drake_mmimit.experiments.explore import run_exploration, write_exploration

    scenario = _scenario(args.scenario)
    if args.seed is not None:
        scenario.random_seed = args.seed
    if args.duration is not None:
        scenario.exploration.duration = args.duration
    run = run_exploration(scenario, args.primitives)
    summary = write_exploration(run, args.out)
    print(
        f"babbled {summary['n_primitives']} primitives of d = {summary['duration']:g} s "
        f"(seed {summary['seed']}): {summary['simulated_seconds']:.1f} s simulated in "
        f"{summary['wall_seconds']:.1f} s wall"
    )
    print(
        f"valid columns {summary['valid_columns']}/{summary['n_primitives']}, touch changes "
        f"{summary['touch_changes']}, mean |dS_V| {summary['mean_abs_vision_displacement_px']:.2f} px, "
        f"hand tracked {100 * summary['tracker_valid_fraction']:.1f}% of ticks, within joint limits: "
        f"{summary['within_joint_limits']}"
    )
    for path in summary["files"].values():
        print(f"wrote {path}")
    print(f"wrote {Path(args.out) / 'exploration.json'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-mmimit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    scene = sub.add_parser("scene", help="simulate the station at home with a scripted key press")
    scene.add_argument("--seconds", type=_positive_float, default=2.0, help="simulated time (s)")
    scene.add_argument("--out", required=True, help="output folder")
    scene.add_argument("--scenario", default=None, help="scenario YAML (default: built-in)")
    scene.set_defaults(func=_cmd_scene)
    explore = sub.add_parser("explore", help="babble actuation primitives and record S and A (paper II-A)")
    explore.add_argument("--primitives", type=_positive_int, required=True, help="N, the number of primitives")
    explore.add_argument("--duration", type=_positive_float, default=None, help="d, each primitive's duration (s)")
    explore.add_argument("--seed", type=int, default=None, help="the scenario's random_seed")
    explore.add_argument("--out", required=True, help="output folder")
    explore.add_argument("--scenario", default=None, help="scenario YAML (default: built-in)")
    explore.set_defaults(func=_cmd_explore)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from drake_mmimit.station import ScenarioError

    try:
        return args.func(args)
    except (ScenarioError, ValueError, FileNotFoundError) as e:  # DatasetError is a ValueError
        print(f"drake-mmimit {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
