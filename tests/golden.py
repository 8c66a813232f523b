"""The deterministic runs of the code before trial noise existed (commit ef54969), kept as a
fixture: with every noise setting at zero a repetition must equal them (#15), within
:data:`TOLERANCE` (#21: a fixture may be recorded on another machine).

``python -m tests.golden`` wrote ``tests/data/deterministic_runs.npz`` at that commit (716d420);
it was written again in #21, with the settings of that code (:func:`as_before_trial_noise`),
when the fingertip marker's carry was mended (a hidden marker now moves with the hand's centre
of its own frame): of its arrays only the range search's joint path changed, by 1.7e-3 rad at
most (its controller read a carried marker at t = 0.73 s), every other one bit for bit the
same. The test ``test_trial_noise.py`` reruns :func:`golden_runs` and compares. What is compared: a
two-primitive babbling (seed 3: its S, A and returns), a one-key demonstration, and 2 s of
imitation of it by the range search (over that babbling) and by the DiffIK baseline (their
joint trajectories and the controller's commands, every tick)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).parent / "data" / "deterministic_runs.npz"

#: How far a rerun may be from the fixture, in its own units (rad for the joint paths, the
#: normalised spaces for S and the demonstration, s for times), absolute. The fixture was
#: recorded on another machine: floating-point kernels (the SIMD paths of the linear algebra,
#: libm) may change the last bits there, and 2 s of contact simulation carries them to
#: 1.2e-14 rad (measured on two machines, #21). 1e-9 is five orders above that and far below
#: anything the run could mean by a change: the encoder noise the trials add is 0.05 deg
#: (8.7e-4 rad), a pixel of the eye is 3e-3 of the image. Bit-for-bit equality is tested
#: within one machine (the same seed twice, ``test_trial_noise.py``).
TOLERANCE = 1e-9


def mismatches(got: dict[str, np.ndarray], expected: dict[str, np.ndarray], atol: float = TOLERANCE) -> dict:
    """The arrays of ``got`` that differ from ``expected`` by more than ``atol`` anywhere (or
    in shape, or are missing): name -> the largest difference (inf for a shape or a name)."""
    out = {}
    for name in sorted(set(got) | set(expected)):
        a, b = got.get(name), expected.get(name)
        if a is None or b is None or np.shape(a) != np.shape(b):
            out[name] = float("inf")
            continue
        worst = float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float)), initial=0.0))
        if not worst <= atol:
            out[name] = worst
    return out


#: The modalities the fixture's babbling recorded (the fingertip's depth came with #22).
FIXTURE_MODALITIES = ("proprioception", "vision", "touch", "orientation", "fingertip")


def as_before_trial_noise(scenario):
    """The settings of the code the golden runs came from: a 2 ms plant step, one babbling
    run, its eye at 15 Hz (the 4 ms step, the segments and the babbling's 5 Hz eye came with
    #15, and are not noise); the servo's reference 10 deg ahead at most, babbling from home
    and the imitation of #14's default, knn20_fingertip (#22 bounded the servo to 1 deg, spread
    babbling over five postures and made the learned press the default), and no lookahead
    (#23)."""
    scenario.plant_config.time_step = 0.002
    scenario.exploration.segment_primitives = 0
    scenario.exploration.tracker_period = 0.0  # the babbling's eye at the senses' rate
    scenario.senses.tracker.period, scenario.senses.tracker.offset = 1.0 / 15.0, 0.0  # the eye at 15 Hz (#21: 5 Hz)
    scenario.arm.servo_period = 0.005  # #21: 10 ms, on the 5 ms step's grid
    scenario.exploration.segment_offsets_deg = []
    scenario.arm.max_following_error_deg = 10.0
    from drake_mmimit.settings import Variant

    Variant("knn20_fingertip").apply(scenario.imitation)  # its lookahead "off": lead 0, the code before #23
    return scenario


def short_scenario(scenario):
    """A one-key demonstration that is over in 4 s (E4), so the runs stay short."""
    d = scenario.demonstration
    d.keys, d.lead_in_s, d.move_s, d.press_s, d.hold_s = ["E4"], 0.2, 1.2, 0.6, 0.4
    d.points = int(np.ceil((d.path_seconds() + 0.2) * d.rate_hz)) + 1
    scenario.random_seed = 3
    return scenario


def golden_runs(scenario) -> dict[str, np.ndarray]:
    """The arrays of the four short runs of ``scenario`` (see the module doc)."""
    from drake_mmimit.pipelines.demonstrate import run_demonstration
    from drake_mmimit.pipelines.explore import run_exploration
    from drake_mmimit.pipelines.imitate import imitate

    scenario = short_scenario(scenario)
    dataset = run_exploration(scenario, 2, progress=False).dataset
    demonstration = run_demonstration(scenario, progress=False).demonstration
    out = {f"S_{m}": b for m, b in dataset.blocks.items() if m in FIXTURE_MODALITIES}
    out["A"] = dataset.A
    out["demo_vision"] = demonstration.vision
    out["demo_fingertip"] = demonstration.fingertip
    for controller in ("range_search", "diffik"):
        scenario.imitation.controller = controller
        result = imitate(dataset, short_demonstration(demonstration, 2.0), scenario, progress=False, record=False)
        out[f"{controller}_q"] = result.joint_positions
        out[f"{controller}_times"] = result.times
    return out


def short_demonstration(demonstration, seconds: float):
    """The demonstration's first ``seconds`` (its presses cut to them)."""
    import dataclasses

    keep = demonstration.times <= seconds + 1e-9
    cut = lambda a: None if a is None else a[keep]  # noqa: E731
    events = [e for e in demonstration.key_events if e.on <= seconds]
    return dataclasses.replace(
        demonstration,
        times=demonstration.times[keep],
        vision=demonstration.vision[keep],
        touch=demonstration.touch[keep],
        vision_valid=cut(demonstration.vision_valid),
        orientation=cut(demonstration.orientation),
        fingertip=cut(demonstration.fingertip),
        fingertip_valid=cut(demonstration.fingertip_valid),
        fingertip_depth=cut(demonstration.fingertip_depth),
        key_events=[(e.key, e.on, min(e.off, seconds)) for e in events],
        notes=[e.key for e in events],
    )


if __name__ == "__main__":
    from drake_mmimit.scenario import Scenario

    runs = golden_runs(as_before_trial_noise(Scenario().noiseless()))
    np.savez_compressed(GOLDEN, **runs)
    print(f"wrote {GOLDEN}: " + ", ".join(f"{k}{v.shape}" for k, v in runs.items()), file=sys.stderr)
