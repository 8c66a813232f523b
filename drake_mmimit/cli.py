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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-mmimit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    scene = sub.add_parser("scene", help="simulate the station at home with a scripted key press")
    scene.add_argument("--seconds", type=_positive_float, default=2.0, help="simulated time (s)")
    scene.add_argument("--out", required=True, help="output folder")
    scene.add_argument("--scenario", default=None, help="scenario YAML (default: built-in)")
    scene.set_defaults(func=_cmd_scene)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from drake_mmimit.station import ScenarioError

    try:
        return args.func(args)
    except (ScenarioError, ValueError, FileNotFoundError) as e:
        print(f"drake-mmimit {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
