"""The paper's figures as PNG bytes, drawn from an experiment's logs (matplotlib).

Figures are matplotlib ``Figure`` objects drawn off-screen, never through pyplot, so
importing this module leaves the caller's backend alone (a notebook's inline plots keep
working). One helper (:func:`png`) turns a figure into bytes; each figure function takes
plain data and follows the robot's joints and modalities (any J, touch optional).
"""

from __future__ import annotations

import io

import matplotlib
import matplotlib.patches
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from mpl_toolkits.axes_grid1.inset_locator import inset_axes, mark_inset
from scipy.spatial import ConvexHull

from drake_mmimit.exploration.wiring import ExplorationRun
from drake_mmimit.imitation.press import DESCEND, HOLD, LIFT, PHASE_NAMES

P_TILDE = "p\u0303"  # p with a tilde: the paper's binarised touch


def png(fig, dpi: int = 110) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def _subplots(nrows: int = 1, ncols: int = 1, *, figsize, **kwargs):
    """(figure, axes) like pyplot's ``subplots``, without pyplot's global state."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _signal_px(run: ExplorationRun, name: str = "vision") -> np.ndarray | None:
    """A tracked point's path in pixels (the hand's centre by default), NaN where not seen."""
    if name not in run.signals or run.image_size is None:
        return None
    xy = run.signals[name] * np.asarray(run.image_size, float)
    xy[~run.valid(name)] = np.nan  # the tracker held its last value: do not draw it
    return xy


def figure_2(run: ExplorationRun) -> bytes:
    """Like the paper's Fig. 2, as panels on one time axis: the velocity commands of every
    joint (Eq. 1), proprioception of every joint, the hand's x and y in the image, and
    touch p~ (the panels follow the modalities the run recorded)."""
    d = run.dataset
    t = run.times
    names = d.joint_names
    vision = _signal_px(run)
    panels = ["command"]
    if "proprioception" in run.signals:
        panels.append("proprioception")
    if vision is not None:
        panels += ["vision_x", "vision_y"]
    if "touch" in run.signals:
        panels.append("touch")
    heights = {"command": 2.0, "proprioception": 2.0, "vision_x": 1.3, "vision_y": 1.3, "touch": 0.9}
    fig, axes = _subplots(
        len(panels),
        1,
        sharex=True,
        figsize=(11, 1.6 + 1.35 * sum(heights[p] for p in panels)),
        gridspec_kw={"height_ratios": [heights[p] for p in panels]},
    )
    axes = np.atleast_1d(axes)
    colours = matplotlib.colormaps["tab10"]
    for ax, panel in zip(axes, panels, strict=True):
        for t0 in run.primitives.start_times:
            ax.axvline(t0, color="0.85", lw=0.6, zorder=0)
        if panel == "command":
            for j, name in enumerate(names):
                ax.step(t, np.rad2deg(run.command[:, j]), where="post", color=colours(j % 10), lw=1.0, label=name)
            ax.set_ylabel("command v\n(deg/s)")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="joint", title_fontsize=8)
        elif panel == "proprioception":
            for j, name in enumerate(names):
                ax.plot(t, run.signals["proprioception"][:, j], color=colours(j % 10), lw=1.0, label=name)
            ax.set_ylabel("proprioception\n(q - lower)/(upper - lower)")
            ax.set_ylim(-0.02, 1.02)
        elif panel in ("vision_x", "vision_y"):
            axis = 0 if panel == "vision_x" else 1
            width, height = run.image_size
            ax.plot(t, vision[:, axis], color="tab:purple", lw=1.0)
            ax.set_ylabel(f"hand {'x' if axis == 0 else 'y'}\n(px of {width if axis == 0 else height})")
        else:
            ax.step(t, run.signals["touch"][:, 0], where="post", color="k", lw=1.0)
            ax.set_ylabel(f"touch {P_TILDE}")
            ax.set_ylim(-0.15, 1.15)
            ax.set_yticks([0, 1])
    axes[-1].set_xlabel("time (s); grey lines: primitive starts t0_i")
    fig.suptitle(
        f"Exploration (like the paper's Fig. 2): N = {d.N} primitives, d = {d.duration:g} s, seed {d.seed}",
        x=0.45,
    )
    fig.tight_layout()
    return png(fig)


def _draw_trajectories(target, run: ExplorationRun, xy_all, marker_size, cmap, demonstrated=None) -> None:
    """Each primitive's trajectory of ``xy_all`` (px) on ``target``, coloured by primitive, with
    its start (o) and end (x); the demonstrated trajectory in black when given."""
    N = run.primitives.N
    for i in range(N):
        xy = xy_all[run.primitive_index == i]
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if len(xy) < 2:
            continue
        colour = cmap(i / max(1, N - 1))
        target.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.3, alpha=0.85)
        target.plot(*xy[0], "o", color=colour, ms=marker_size, mfc="none")
        target.plot(*xy[-1], "x", color=colour, ms=marker_size)
    if demonstrated is not None:
        target.plot(demonstrated[:, 0], demonstrated[:, 1], "k-", lw=2.0, label="demonstrated")


def _zoom_on_explored(ax, run: ExplorationRun, vision, demonstrated_px, cmap) -> None:
    """An inset on the region the hand's centre explored (and the demonstration covers)."""
    width, height = run.image_size
    finite = vision[np.all(np.isfinite(vision), axis=1)]
    if demonstrated_px is not None:
        finite = np.vstack([finite, demonstrated_px[np.all(np.isfinite(demonstrated_px), axis=1)]])
    if not len(finite):
        return
    lo, hi = finite.min(axis=0), finite.max(axis=0)
    centre, half = (lo + hi) / 2, max(8.0, 0.6 * float(np.max(hi - lo)))
    zoom = inset_axes(ax, width="42%", height="42%", loc="lower right", borderpad=1.0)
    if run.final_image is not None:
        zoom.imshow(run.final_image, alpha=0.5, extent=(0, width, height, 0))
    _draw_trajectories(zoom, run, vision, 5, cmap, demonstrated_px)
    zoom.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] + half, centre[1] - half))
    zoom.set_aspect("equal")
    zoom.tick_params(labelsize=7)
    zoom.set_title(f"zoom: {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} px explored (hand centre)", fontsize=8)
    mark_inset(ax, zoom, loc1=2, loc2=4, fc="none", ec="0.3", lw=0.8)


def _fingertip_panel(ax, run: ExplorationRun, fingertip, keys_px, cmap) -> None:
    """The fingertip marker's trajectories, the region they cover (their convex hull) and the
    keys' pressing points (``keys_px``, when given)."""
    width, height = run.image_size
    if run.final_image is not None:
        ax.imshow(run.final_image, alpha=0.35, extent=(0, width, height, 0))
    _draw_trajectories(ax, run, fingertip, 4, cmap)
    points = fingertip[np.all(np.isfinite(fingertip), axis=1)]
    title = "the playing fingertip's marker"
    if len(points) >= 3:
        hull = ConvexHull(points)
        ring = points[np.r_[hull.vertices, hull.vertices[:1]]]
        ax.fill(ring[:, 0], ring[:, 1], color="tab:orange", alpha=0.15, label="babbled region")
        ax.plot(ring[:, 0], ring[:, 1], color="tab:orange", lw=1.5)
        lo, hi = points.min(axis=0), points.max(axis=0)
        title += f": {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} px explored"
    if keys_px:
        xs = [float(p[0]) for p in keys_px.values()]
        title += f"; the octave's keys span x {min(xs):.0f}-{max(xs):.0f} px"
        for name, (x, y) in keys_px.items():
            black = "#" in name
            ax.plot(x, y, "s" if black else "o", color="k" if black else "w", mec="k", ms=5, zorder=6)
            offset = (0, -9 if black else 7)
            ax.annotate(name, (x, y), xytext=offset, textcoords="offset points", ha="center", fontsize=7, zorder=6)
    ax.set(xlim=(0, width), ylim=(height, 0), xlabel="image x (px)", ylabel="image y (px)")
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)


def figure_4(
    run: ExplorationRun, demonstrated_px: np.ndarray | None = None, keys_px: dict[str, np.ndarray] | None = None
) -> bytes:
    """Like the paper's Fig. 4: the explored visual trajectories (the hand's centre in the
    image during each primitive) over the last eye image, coloured by primitive, with the
    start (o) and end (x) of each, a zoom on the explored region, and (when given, (T, 2)
    px) the demonstrated trajectory in black. When the run saw the playing fingertip's marker,
    a second panel draws its trajectories, the region they cover (their convex hull) and, with
    ``keys_px`` (note -> its key's pressing point in the image, px), the keys: what of the
    keyboard babbling covered."""
    vision = _signal_px(run)
    if vision is None:
        raise ValueError("figure_4: the run recorded no vision (or no image size)")
    fingertip = _signal_px(run, "fingertip")
    width, height = run.image_size
    N = run.primitives.N
    cmap = matplotlib.colormaps["viridis"]
    panels = 2 if fingertip is not None else 1
    fig, axes = _subplots(1, panels, figsize=(8.4 * panels, 5.6))
    axes = np.atleast_1d(axes)
    ax = axes[0]
    if run.final_image is not None:
        ax.imshow(run.final_image, alpha=0.5, extent=(0, width, height, 0))
    _draw_trajectories(ax, run, vision, 4, cmap, demonstrated_px)
    if demonstrated_px is not None:
        ax.legend(loc="upper left", fontsize=8)
    ax.set(xlim=(0, width), ylim=(height, 0), xlabel="image x (px)", ylabel="image y (px)")
    ax.set_title(f"Explored visual trajectories (like the paper's Fig. 4), N = {N}: o start, x end", fontsize=10)
    ax.set_aspect("equal")
    _zoom_on_explored(ax, run, vision, demonstrated_px, cmap)
    if fingertip is not None:
        _fingertip_panel(axes[1], run, fingertip, keys_px, cmap)
    scalar = ScalarMappable(cmap=cmap, norm=Normalize(0, max(1, N - 1)))
    fig.colorbar(scalar, ax=list(axes), fraction=0.02, pad=0.02, label="primitive i")
    return png(fig)


def figure_5(result) -> bytes:
    """Like the paper's Fig. 5, for one imitation (an ImitationResult): the vision error over
    time (px), and executed against reference for each modality: the hand's (or fingertip's) x
    and y in the image, the fingertip's depth when imitated, touch p~ (with the press's phase
    shaded behind it when the press is a phase of its own), and the held joint(s)."""
    t = result.times
    size = np.asarray(result.image_size, float)
    panels = ["error", "vision_x", "vision_y"]
    if "fingertip_depth" in result.reference:
        panels.append("depth")
    if "touch" in result.reference:
        panels.append("touch")
    if "proprioception" in result.reference:
        panels.append("proprioception")
    fig, axes = _subplots(len(panels), 1, sharex=True, figsize=(10, 1.2 + 1.9 * len(panels)))
    for ax, panel in zip(axes, panels, strict=True):
        if panel == "error":
            ax.plot(t, result.vision_error_px(), color="tab:red", lw=1.2)
            ax.set_ylabel(f"{'hand' if result.visual == 'vision' else 'fingertip'} error\n|s_V - r_V| (px)")
        elif panel in ("vision_x", "vision_y"):
            k = 0 if panel == "vision_x" else 1
            visual = result.visual
            ax.plot(t, result.reference[visual][:, k] * size[k], color="k", lw=1.5, label="reference (teacher)")
            ax.plot(t, result.executed[visual][:, k] * size[k], color="tab:blue", lw=1.2, label="executed (robot)")
            ax.set_ylabel(f"{'hand' if visual == 'vision' else 'fingertip'} {'xy'[k]} (px)")
            if k == 0:
                ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        elif panel == "depth":
            mm = result.depth_mm_per_unit
            near = result.depth_near_mm
            ax.plot(t, near + mm * result.reference["fingertip_depth"][:, 0], color="k", lw=1.5, label="reference")
            ax.plot(t, near + mm * result.executed["fingertip_depth"][:, 0], color="tab:blue", lw=1.2, label="executed")
            ax.set_ylabel("fingertip depth\nfrom the eye (mm)")
            ax.invert_yaxis()  # deeper (pressed) down, as the key goes
        elif panel == "touch":
            if result.press_phase is not None and len(result.press_phase):
                _shade_phases(ax, t, result.press_phase)
            ax.step(t, result.reference["touch"][:, 0], where="post", color="k", lw=1.5, label=f"reference {P_TILDE}*")
            true = result.true_touch if result.true_touch is not None else result.executed["touch"][:, 0]
            ax.step(t, true + 0.03, where="post", color="tab:blue", lw=1.2, label=f"executed {P_TILDE}")
            if result.inferred_touch is not None:
                ax.step(t, result.inferred_touch - 0.03, where="post", color="tab:green", lw=1.2, label="inferred")
            ax.set_ylabel(f"touch {P_TILDE}")
            ax.set_yticks([0, 1])
            ax.set_ylim(-0.2, 1.2)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        else:
            for j, name in enumerate(result.constrained_joints):
                ax.plot(t, result.reference["proprioception"][:, j], color="k", lw=1.5, label=f"{name} reference")
                ax.plot(t, result.executed["proprioception"][:, j], color="tab:blue", lw=1.2, label=f"{name} executed")
            ax.set_ylabel("held joint\n(normalised)")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    axes[-1].set_xlabel("time (s) from the start of the imitation; one sample per control tick")
    score = result.score
    strict = "note-accurate" if score.note_accurate else "NOT note-accurate"
    beat = ""
    if score.onset_errors:
        beat = (
            f", {'on the beat' if score.on_the_beat else 'not on the beat'} "
            f"(onsets {float(np.median(score.onset_errors)):+.2f} s), key F1 {score.f1:.2f}"
        )
    verdict = (
        f"{strict if score.windows else 'no presses to score'}, "
        f"{score.windows_right}/{len(score.windows)} windows right{beat}; lenient: "
        f"{'success' if result.success else 'failure'}{', clean' if result.clean_success else ''}"
    )
    fig.suptitle(
        f"Imitation (like the paper's Fig. 5): demonstrated {' '.join(result.notes_demonstrated)}, "
        f"played {' '.join(result.notes_played) or '(none)'} ({verdict})",
        x=0.45,
    )
    fig.tight_layout()
    return png(fig)


#: The press's phases (drake_mmimit.imitation.press) as Fig. 5 shades them: follow unshaded.
_SHADES = ((DESCEND, "tab:orange"), (HOLD, "tab:green"), (LIFT, "tab:purple"))
PHASE_COLOURS = {code: (colour, PHASE_NAMES[code]) for code, colour in _SHADES}


def _shade_phases(ax, t: np.ndarray, phase: np.ndarray) -> None:
    """Bands behind a panel where the press was descending, holding or lifting."""
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.2
    for code, (colour, name) in PHASE_COLOURS.items():
        on = np.asarray(phase) == code
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for k, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
            ax.axvspan(t[a], t[b - 1] + step, color=colour, alpha=0.15, lw=0, label=name if k == 0 else None)


GROUP_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]


def figure_5_repetitions(groups: dict[str, list[dict]]) -> bytes:
    """Like the paper's Fig. 5 over repetitions: the vision error (px) over time, then the
    executed (coloured, one line per repetition) against the reference (black) in the
    vision space (image coordinates over the image size), in touch and in the held joint
    (normalised by its range), one colour per group (e.g. N = 20, N = 50). ``groups`` maps a
    label to results as the imitation trials return them (with their ``series``)."""
    fig, axes = _subplots(1, 4, figsize=(17, 4.2))
    drawn_reference = set()
    for g, (label, results) in enumerate(groups.items()):
        colour = GROUP_COLOURS[g % len(GROUP_COLOURS)]
        for k, r in enumerate(results):
            s = r["series"]
            t = np.asarray(s["times"])
            kw = {
                "color": colour,
                "lw": 0.9,
                "alpha": float(np.clip(6.0 / max(1, len(results)), 0.12, 0.55)),  # many runs: fainter
                "label": f"{label} ({len(results)} runs)" if k == 0 else None,
            }
            axes[0].plot(t, s["vision_error_px"], **kw)
            ex, ref = s["executed"], s["reference"]
            visual = "vision" if "vision" in ex else "fingertip"
            v = np.asarray(ex[visual])
            axes[1].plot(v[:, 0], v[:, 1], **kw)
            if "touch" in ex:
                axes[2].step(t, np.asarray(ex["touch"])[:, 0] + 0.03 * (g + 1), where="post", **kw)
            if "proprioception" in ex:
                axes[3].plot(t, np.asarray(ex["proprioception"])[:, 0], **kw)
            if "reference" not in drawn_reference:
                drawn_reference.add("reference")
                rv = np.asarray(ref[visual])
                axes[1].plot(rv[:, 0], rv[:, 1], "k-", lw=2.2, label="reference (demonstrated)", zorder=5)
                if "touch" in ref:
                    axes[2].step(
                        t, np.asarray(ref["touch"])[:, 0], "k-", where="post", lw=2.2, label="reference", zorder=5
                    )
                if "proprioception" in ref:
                    axes[3].plot(t, np.asarray(ref["proprioception"])[:, 0], "k-", lw=2.2, label="reference", zorder=5)
    axes[0].set(xlabel="time (s)", ylabel="vision error (px)", title="vision error over time")
    axes[1].set(xlabel="image x / width", ylabel="image y / height", title="vision space")
    axes[1].invert_yaxis()
    axes[2].set(xlabel="time (s)", ylabel="touch (p~, offset per group)", title="touch", ylim=(-0.1, 1.25))
    axes[3].set(xlabel="time (s)", ylabel="held joint (fraction of its range)", title="proprioception (held joint)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Multimodal imitation over repetitions (like the paper's Fig. 5): executed vs reference")
    fig.tight_layout()
    return png(fig)


def figure_learning_curve(rows: list[dict]) -> bytes:
    n = np.array([r["primitives"] for r in rows], float)
    rate = np.array([r["rate"] for r in rows])
    lo = np.array([r["wilson95_low"] for r in rows])
    hi = np.array([r["wilson95_high"] for r in rows])
    clean = np.array([r["clean_successes"] / r["repetitions"] for r in rows])
    fig, ax = _subplots(figsize=(7.2, 5.2))
    ax.fill_between(n, lo, hi, color="tab:blue", alpha=0.18, label="95% Wilson interval")
    if all("note_accurate" in r for r in rows):
        strict = np.array([r["note_accurate"] / r["repetitions"] for r in rows])
        ax.plot(n, strict, "D-", color="tab:red", label="note-accurate (the right key at the right moment)")
    ax.plot(n, rate, "o-", color="tab:blue", label="lenient success (demonstrated notes in order)")
    ax.plot(n, clean, "s--", color="tab:green", label="clean success (nothing else)")
    ax.plot([50], [0.9], "k*", ms=12, label="paper, N = 50: 45/50")
    ax.set(xlabel="N, primitives babbled", ylabel="success rate", ylim=(-0.02, 1.02), xticks=n)
    ax.set_title(f"Learning curve: success against babbling ({rows[0]['repetitions']} repetitions per N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    fig.tight_layout()
    return png(fig)


def figure_table1(rows: list[dict], modalities) -> bytes:
    fig, axes = _subplots(1, 3, figsize=(15, 4.4), sharey=True)
    x = np.arange(len(rows))
    for ax, m in zip(axes, modalities, strict=True):
        med = np.array([row[f"{m}_relative"][0] for row in rows])
        lo = med - np.array([row[f"{m}_relative"][1] for row in rows])
        hi = np.array([row[f"{m}_relative"][2] for row in rows]) - med
        ax.errorbar(x - 0.12, med, yerr=[lo, hi], fmt="o", color="tab:blue", capsize=3, label="ours (relative)")
        px = [i for i, row in enumerate(rows) if row["paper"]]
        pm = np.array([rows[i]["paper"][m][0] for i in px])
        plo = pm - np.array([rows[i]["paper"][m][1] for i in px])
        phi = np.array([rows[i]["paper"][m][2] for i in px]) - pm
        ax.errorbar(np.array(px) + 0.12, pm, yerr=[plo, phi], fmt="s", color="k", capsize=3, label="paper")
        ax.set_xticks(x, [row["row"] for row in rows], rotation=30)
        ax.set_title(f"{m}: median [25th; 75th]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("error (ours: / column max; paper: its normalisation)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Table I: effect of r and N ({rows[0]['repetitions']} repetitions per row)")
    fig.tight_layout()
    return png(fig)


def figure_piano_roll(score, played, note_names, t_end: float | None = None, title: str = "") -> bytes:
    """The piano roll of one run (issue "Play the piece"): key against time on one axis.
    Each demonstrated press is a grey bar on its key (its window, widened by the score's
    tolerance but never past the middle of the gap to the next press, a lighter band around
    it); each note the robot played is a bar on its key,
    green when it is its window's one right note, red otherwise (a wrong key, a re-strike,
    a stray note). ``score`` is a :class:`~drake_mmimit.score.StrictScore`, ``played`` the
    robot's :class:`~drake_mmimit.score.NoteSpan` list, on the same clock. Each window's
    onset error is drawn: a line from the teacher's onset to the robot's, labelled with
    it (s)."""
    names = list(note_names)
    right = [w.sounded[0] for w in score.windows if w.right]
    ends = [w.end for w in score.windows] + [s.on for s in played]
    t_end = t_end if t_end is not None else (max(ends) + 1.0 if ends else 1.0)
    fig, ax = _subplots(figsize=(9, 3.8))
    tol = score.tolerance_s
    for w in score.windows:
        k = names.index(w.key)
        ax.barh(k, w.end - w.start, left=w.start, height=0.9, color="0.88", zorder=1)
        ax.barh(k, w.press_off - w.press_on, left=w.press_on, height=0.9, color="0.55", zorder=2)
    for s in played:
        off = min(s.off, t_end)
        colour = "tab:green" if any(s is r for r in right) else "tab:red"
        ax.barh(names.index(s.key), max(off - s.on, 0.05), left=s.on, height=0.5, color=colour, zorder=3)
    for w in score.windows:
        if w.onset_error is None:
            continue
        k = names.index(w.key)
        late = abs(w.onset_error) > score.beat_tolerance_s
        ax.plot([w.press_on, w.press_on + w.onset_error], [k + 0.42, k + 0.42], color="k", lw=1.2, zorder=4)
        ax.plot([w.press_on], [k + 0.42], "|", color="k", ms=7, zorder=4)
        ax.annotate(
            f"{w.onset_error:+.2f} s",
            (w.press_on + w.onset_error, k + 0.42),
            xytext=(3, 1),
            textcoords="offset points",
            fontsize=7,
            color="tab:red" if late else "k",
            zorder=4,
        )
    handles = [
        matplotlib.patches.Patch(color="0.55", label="teacher's press"),
        matplotlib.patches.Patch(color="0.88", label=f"its window (+-{tol:g} s, never past mid-gap)"),
        matplotlib.patches.Patch(color="tab:green", label="robot: the window's right note"),
        matplotlib.patches.Patch(color="tab:red", label="robot: wrong, extra or stray"),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=4, fontsize=8, frameon=False)
    ax.set_yticks(range(len(names)), names)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set_xlim(0.0, t_end)
    ax.set_xlabel("time (s, imitation clock)")
    ax.grid(axis="x", alpha=0.3)
    verdict = "note-accurate" if score.note_accurate else "NOT note-accurate"
    if score.windows and score.onset_errors:
        median = float(np.median(score.onset_errors))
        verdict += f" ({'on the beat' if score.on_the_beat else 'not on the beat'}, onsets {median:+.2f} s median)"
    verdict = verdict if score.windows else "no presses to score"
    head = f"{title}: " if title else ""
    ax.set_title(
        f"{head}{verdict}, {score.windows_right}/{len(score.windows)} windows right, "
        f"{len(score.stray)} stray, key F1 {score.f1:.2f}",
        fontsize=10,
    )
    return png(fig)
