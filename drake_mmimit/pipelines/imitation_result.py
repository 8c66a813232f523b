"""The record of one imitation (paper sections II-B, III-A): :class:`ImitationResult`, the
executed and reference trajectories, the notes, and the measures read off them (the strict
score, the paper's lenient success, the errors per modality), with :meth:`ImitationResult.summary`
and :meth:`ImitationResult.series`, what result.json holds.
"""

from dataclasses import dataclass, field

import numpy as np

from drake_mmimit.pipelines.harness import Run
from drake_mmimit.score import (
    DEFAULT_BEAT_TOLERANCE_S,
    DEFAULT_TOLERANCE_S,
    NoteSpan,
    StrictScore,
    clean_success,
    lenient_success,
    lenient_success_match,
    strict_score,
)


@dataclass
class ImitationResult:
    """One imitation: executed and reference trajectories per modality (T x rows, in the
    normalised spaces, sampled at the controller's ticks), the notes, and the measures."""

    times: np.ndarray
    executed: dict[str, np.ndarray]
    reference: dict[str, np.ndarray]
    notes_demonstrated: list[str]
    notes_played: list[str]
    note_on_times: list[float]
    neighbours: np.ndarray
    void_searches: int
    skipped_ticks: int
    constrained_joints: list[str]
    constrained_deviation_deg: list[float]
    joint_positions: np.ndarray
    image_size: tuple[int, int]
    variant: dict
    inferred_touch: np.ndarray | None = None
    true_touch: np.ndarray | None = None
    blind_eye: dict | None = None  # the blind stretches and the inferred image point's error
    wall_seconds: float = 0.0
    frames: list[np.ndarray] = field(default_factory=list, repr=False)
    frame_times: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    frame_centres_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    frame_valid: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    provenance: dict = field(default_factory=dict)
    # The visual reference as the TrajectorySource holds it (for drawing it on the frames).
    reference_breaks: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    reference_values: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)), repr=False)
    replay: Run | None = field(default=None, repr=False)  # the run, to write its Meshcat replay
    # The strict score's inputs (issue "Play the piece"): the teacher's presses and the robot's
    # notes on the imitation's clock, the window tolerance, and who pressed each note how hard.
    presses: list[NoteSpan] = field(default_factory=list)
    played: list[NoteSpan] = field(default_factory=list)
    tolerance_s: float = DEFAULT_TOLERANCE_S
    beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S
    tempo_bpm: float = 0.0  # the piece's (0: the paper's slow task), for the MIDI files
    # The piece's later tempi (s on the imitation's clock, bpm) when it follows a tempo map.
    tempo_changes: list[tuple[float, float]] = field(default_factory=list)
    press_forces: dict = field(default_factory=dict)
    # (T,) whether the robot's fingertip marker was seen at each control tick (else carried).
    fingertip_seen: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    # Learning while playing: whether it ran, the columns it added, the time probing.
    learning: bool = False
    learned_columns: int = 0
    learning_seconds: float = 0.0
    probing: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)  # (T,) a probe's tick
    # (T,) the press's phase at each control tick (drake_mmimit.imitation.press: 0 follow, 1
    # descend, 2 hold, 3 lift), when the press is a phase of its own; the depth's scale for figures.
    press_phase: np.ndarray | None = field(default=None, repr=False)
    depth_near_mm: float = 200.0
    depth_mm_per_unit: float = 400.0
    # How the run was made: the package version, the seeds, the controller and variant,
    # the trial noise and the whole scenario (LoadScenario(data=run["scenario_yaml"]) rebuilds it).
    run: dict = field(default_factory=dict)
    # (T, J) rad/s: the velocity command as the arm applied it at each control tick.
    commands: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)

    @property
    def score(self) -> StrictScore:
        """The strict score: each teacher press's window sounds its key once, nothing else."""
        t_end = float(self.times[-1]) if len(self.times) else None
        return strict_score(
            self.presses, self.played, tolerance_s=self.tolerance_s, t_end=t_end, beat_tolerance_s=self.beat_tolerance_s
        )

    @property
    def note_accurate(self) -> bool:
        return self.score.note_accurate

    @property
    def success(self) -> bool:
        """The demonstrated notes occur in order in the notes played (the paper's III-A)."""
        return lenient_success(self.notes_played, self.notes_demonstrated)

    @property
    def clean_success(self) -> bool:
        """The notes played, immediate repeats merged, are exactly the demonstrated ones
        (merged too: a melody's repeated note, E4 E4 E4, is one run of E4 on both sides; the
        strict score counts its presses)."""
        return clean_success(self.notes_played, self.notes_demonstrated)

    @property
    def wrong_notes(self) -> list[str]:
        """The notes played that are not the in-order match of the demonstrated ones."""
        _, matched = lenient_success_match(self.notes_played, self.notes_demonstrated)
        return [n for i, n in enumerate(self.notes_played) if i not in matched]

    def errors(self) -> dict[str, float]:
        """Mean absolute error between executed and reference, per modality, normalised."""
        return {m: float(np.mean(np.abs(self.executed[m] - self.reference[m]))) for m in self.reference}

    @property
    def visual(self) -> str:
        """The imitated visual modality: "vision" (the hand's centre) or "fingertip"."""
        return "fingertip" if "fingertip" in self.reference else "vision"

    def vision_error_px(self) -> np.ndarray:
        """(T,) distance between the tracked visual quantity (the hand's centre, or the
        fingertip's marker when that is imitated) and its reference, in pixels."""
        d = (self.executed[self.visual] - self.reference[self.visual]) * np.asarray(self.image_size, float)
        return np.linalg.norm(d, axis=1)

    def touch_error_percent(self) -> dict[str, float]:
        """Percentage of control ticks where eps_T != 0 (paper III-C): for the executed (true,
        measured) touch and, when inferred, for the inferred touch."""
        ref = self.reference.get("touch")
        if ref is None:
            return {}
        true = self.true_touch if self.true_touch is not None else self.executed["touch"][:, 0]
        out = {"executed": 100.0 * float(np.mean(np.abs(true - ref[:, 0]) > 0.5))}
        if self.inferred_touch is not None:
            out["inferred"] = 100.0 * float(np.mean(np.abs(self.inferred_touch - ref[:, 0]) > 0.5))
            out["inferred_agrees_with_reference"] = 100.0 - out["inferred"]
        return out

    def other_contact(self) -> dict:
        """What touched the keyboard besides the playing fingertip, and how hard: the
        largest such force over the run (N), its geometry and when (on the imitation's clock),
        and the clause the verdict ends with."""
        forces = self.press_forces
        force = float(forces.get("largest_other_force_n", 0.0))
        who = forces.get("largest_other_presser")
        if not who or force <= 0.0:
            said = "nothing but the playing fingertip touched the keys"
        else:
            said = (
                f"besides the playing fingertip, {who.split('::')[-1]} touched the keys "
                f"({force:.1f} N at {forces.get('largest_other_time_s', float('nan')):.1f} s)"
            )
        return {"largest_force_n": force, "geometry": who if force > 0.0 else None, "said": said}

    def series(self) -> dict:
        """Every tick's time, executed and reference per modality and neighbours, the teacher's
        presses and the robot's notes (and the press phase and the inferred touch when logged):
        result.json's ``series``."""
        series = {
            "times": self.times.tolist(),
            "executed": {m: v.tolist() for m, v in self.executed.items()},
            "reference": {m: v.tolist() for m, v in self.reference.items()},
            "neighbours": self.neighbours.tolist(),
            "teacher_presses": [list(p) for p in self.presses],
            "robot_notes": [[n.key, n.on, n.off if np.isfinite(n.off) else None] for n in self.played],
        }
        if self.press_phase is not None:
            series["press_phase"] = self.press_phase.tolist()
        if self.inferred_touch is not None:
            series["inferred_touch"] = self.inferred_touch.tolist()
        return series

    def summary(self) -> dict:
        """The run's numbers and verdict: result.json but its ``series`` (:meth:`series`) and its
        ``files`` (what :func:`~drake_mmimit.pipelines.imitation_files.write_imitation` wrote, in
        the summary it returns)."""
        px = self.vision_error_px()
        score = self.score
        contact = self.other_contact()
        return {
            "note_accurate": score.note_accurate,
            "on_the_beat": score.on_the_beat,
            "note_f1_onset": score.notes_onset.f1,
            "note_f1_onset_offset": score.notes_onset_offset.f1,
            "tempo_bpm": self.tempo_bpm,
            "tempo_changes": [[round(t, 3), bpm] for t, bpm in self.tempo_changes],
            "strict": {**score.to_dict(), "other_contact": contact},
            "verdict": f"{score.verdict()}; {contact['said']}",
            "press_forces": self.press_forces,
            "fingertip_seen_percent": 100.0 * float(self.fingertip_seen.mean()) if len(self.fingertip_seen) else None,
            "notes_demonstrated": self.notes_demonstrated,
            "notes_played": self.notes_played,
            "note_on_times_s": [round(t, 3) for t in self.note_on_times],
            "success": self.success,
            "clean_success": self.clean_success,
            "wrong_notes": self.wrong_notes,
            "errors_normalised": self.errors(),
            "vision_error_px": {"mean": float(px.mean()), "median": float(np.median(px)), "max": float(px.max())},
            "touch_error_percent": self.touch_error_percent(),
            "blind_eye": self.blind_eye,
            "void_searches": self.void_searches,
            "skipped_ticks": self.skipped_ticks,
            "learning_while_playing": {
                "mode": "on" if self.learning else "off",
                "columns_added": self.learned_columns,
                "seconds_probing": self.learning_seconds,
            },
            "control_ticks": len(self.times),
            "neighbours_per_tick": {
                "median": float(np.median(self.neighbours)),
                "min": int(self.neighbours.min()),
                "max": int(self.neighbours.max()),
            },
            "constrained_joints": self.constrained_joints,
            "constrained_max_deviation_deg": self.constrained_deviation_deg,
            "variant": self.variant,
            "wall_seconds": self.wall_seconds,
            "run": self.run,
        }


def presses_line(summary: dict) -> str:
    """Who pressed which key and how hard, and the largest force from anything else."""
    forces = summary["press_forces"]
    pressed = ", ".join(
        f"{n['key']}@{n['on_s']:.1f}s by {(n['presser'] or '?').split('::')[-1]} {n['peak_force_n']:.1f} N"
        for n in forces["notes"]
    )
    other = forces["largest_other_presser"]
    return (
        f"who pressed what: {pressed or '(nothing)'}; peak press {forces['peak_press_force_n']:.1f} N; "
        f"largest force on the keyboard from anything but the playing fingertip: "
        f"{forces['largest_other_force_n']:.1f} N" + (f" ({other.split('::')[-1]})" if other else "")
    )


def report_lines(summary: dict) -> list[str]:
    """What a run of the imitation measured, a line each, as the CLI prints it (from
    :meth:`ImitationResult.summary`): the strict verdict first (the right key at the right
    moment, nothing else), who pressed what, the notes, the lenient success beside the strict
    one, the errors, the held joints, learning while playing and touch's errors."""
    lines = [summary["verdict"], presses_line(summary)]
    lines.append(f"notes demonstrated: {' '.join(summary['notes_demonstrated'])}")
    lines.append(f"notes played:       {' '.join(summary['notes_played']) or '(none)'}")
    lines.append(
        f"lenient, beside it: the paper's success (demonstrated notes in order, others allowed) "
        f"{summary['success']}; clean success (nothing else, repeats merged) {summary['clean_success']}; "
        f"wrong notes: {' '.join(summary['wrong_notes']) or '(none)'}"
    )
    errors = ", ".join(f"{m} {v:.3f}" for m, v in summary["errors_normalised"].items())
    px = summary["vision_error_px"]
    lines.append(
        f"mean |executed - reference| (normalised): {errors}; "
        f"{'fingertip' if 'fingertip' in summary['errors_normalised'] else 'hand'} error {px['mean']:.1f} px mean, "
        f"{px['median']:.1f} px median"
    )
    if summary.get("fingertip_seen_percent") is not None:
        lines.append(
            f"the robot's fingertip marker was seen on {summary['fingertip_seen_percent']:.0f}% of control ticks "
            "(carried with the hand's tracked motion on the others)"
        )
    held = ", ".join(
        f"{n} {d:.1f} deg"
        for n, d in zip(summary["constrained_joints"], summary["constrained_max_deviation_deg"], strict=True)
    )
    lines.append(
        f"held joint(s) max deviation: {held or '(none)'}; void searches {summary['void_searches']} of "
        f"{summary['control_ticks']} ticks; neighbours per tick median {summary['neighbours_per_tick']['median']:g}"
    )
    learning = summary["learning_while_playing"]
    if learning["mode"] == "on":
        lines.append(
            f"learning while playing: {learning['columns_added']} columns added to S and A, "
            f"{learning['seconds_probing']:.1f} s probing"
        )
    if summary["touch_error_percent"]:
        inferred = "inferred" in summary["touch_error_percent"]
        lines.append(
            "ticks with touch error != 0: "
            + ", ".join(f"{k} {v:.1f}%" for k, v in summary["touch_error_percent"].items())
            + (" (paper III-C, one note with the skin dead: executed 14.8%, inferred 4%)" if inferred else "")
        )
    return lines
