"""The speed and scale benchmarks (issue #10), measured side by side in one run, reported as
ratios where absolute times drift (these machines are noisy).

1. ``loop``: wall time of the closed-loop imitation diagram (station, senses, controller,
   references, log) against the bare station replaying the same arm motion with the camera
   rendered at the tracker's rate, on the same episode.
2. ``controller``: one ``RangeSearchImitationController`` update at N = 50 ... 10^6
   synthetic primitives of the real shapes, with the kd-tree and by brute force; build time
   and memory; for the default (learned_press: the 20 columns babbled nearest the posture, a
   local sensorimotor Jacobian, the press phase), the former default (knn20_fingertip) and
   the paper's (r = 0.3, pinv).
3. ``diffik``: one range-search update against one Drake DifferentialInverseKinematics step
   (``DiffIKImitationController``) on the same arm and target, N = 50 ... 10^4.
4. ``piano``: ``drake-mmimit piano`` with its defaults, wall time, and simulated seconds per
   wall second of each phase.
5. ``profile``: where the closed loop's time goes (physics, rendering, tracking, our
   Python systems), from cProfile.

Each writes ``OUT/<name>.json``; ``OUT/benchmarks.md`` holds every table.
"""

from __future__ import annotations

import cProfile
import json
import multiprocessing
import pstats
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.inverse_kinematics import DoDifferentialInverseKinematics
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import TrajectorySource
from pydrake.systems.sensors import ImageRgba8U
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit import icub_constants as K
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.imitation.diffik import DiffIKImitationController
from drake_mmimit.imitation.search import RangeSearchImitation
from drake_mmimit.imitation.servo import TeacherPace
from drake_mmimit.imitation.servo_controller import LearnedServoController
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import Scenario
from drake_mmimit.senses import ModalityNormalisation
from drake_mmimit.settings import Variant
from drake_mmimit.station import MakeStation

#: the active rows of each measured variant: the held joint, the visual quantity, touch
ROWS = {"proprioception": [2], "vision": None, "touch": None}
FINGERTIP_ROWS = {"proprioception": [2], "fingertip": None, "touch": None}
DEPTH_ROWS = {"proprioception": [2], "fingertip": None, "fingertip_depth": None, "touch": None}
#: the variants measured: the default (learned_press), the former default, the paper's
MEASURED = {"learned_press": DEPTH_ROWS, "knn20_fingertip": FINGERTIP_ROWS, "paper": ROWS}


# ------------------------------------------------------------------------------ 1. loop
class CameraReader(LeafSystem):
    """Reads the eye's image at a period (renders it), as the tracker would, nothing else."""

    def __init__(self, width: int, height: int, period: float):
        super().__init__()
        self._image = self.DeclareAbstractInputPort("color_image", Value(ImageRgba8U(width, height)))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._read)

    def _read(self, context):
        self._image.Eval(context)


def bare_station_replay(scenario: Scenario, times: np.ndarray, q: np.ndarray) -> float:
    """Wall time of the bare station replaying the joint path ``q`` (T x 7 at ``times``)
    through its velocity input, the camera read at the tracker's rate."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario))
    v = np.diff(q, axis=0) / np.diff(times)[:, None]
    v = np.vstack([v, np.zeros((1, q.shape[1]))])
    velocity = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, v.T)))
    end = times[-1] + 1.0
    clock = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, end], [[0.0, end]])))
    builder.Connect(velocity.get_output_port(), station.GetInputPort("icub.velocity"))
    builder.Connect(clock.get_output_port(), station.GetInputPort("icub.command_timestamp"))
    cam = scenario.eye.camera
    reader = builder.AddSystem(CameraReader(cam.width, cam.height, scenario.senses.tracker.period))
    builder.Connect(station.GetOutputPort("camera.rgb_image"), reader.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    wall = time.perf_counter()
    simulator.AdvanceTo(float(times[-1]))
    return time.perf_counter() - wall


def bench_loop(dataset: SensorimotorDataset, demonstration, scenario: Scenario) -> dict:
    result = imitate(dataset, demonstration, scenario, progress=False, record=False)
    start = scenario.imitation.start_s
    times = np.r_[0.0, result.times + start]
    q = np.vstack([np.deg2rad(scenario.arm.home_deg), result.joint_positions])
    bare = bare_station_replay(scenario, times, q)
    full = result.wall_seconds
    return {
        "simulated_s": float(times[-1]),
        "closed_loop_wall_s": full,
        "bare_station_wall_s": bare,
        "ratio": full / bare,
        "target_ratio": 1.25,
    }


# ------------------------------------------------------------------------ 2. controller
def synthetic_dataset(n: int, seed: int = 0) -> SensorimotorDataset:
    """N primitives of the real shapes and spreads (iCub arm, its modalities, where each
    stroke started), random."""
    rng = np.random.default_rng(seed)
    touch = rng.choice([-1.0, 0.0, 1.0], size=(1, n), p=[0.04, 0.92, 0.04])
    blocks = {
        "proprioception": rng.normal(0, 0.03, (7, n)),
        "vision": rng.normal(0, 0.04, (2, n)),
        "touch": touch,
        "orientation": rng.normal(0, 0.02, (1, n)),
        "fingertip": rng.normal(0, 0.04, (2, n)),
        "fingertip_depth": rng.normal(0, 0.03, (1, n)),
    }
    starts = {m: rng.uniform(0.2, 0.8, b.shape) for m, b in blocks.items()}
    A = rng.uniform(-0.17, 0.17, (7, n))
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    return SensorimotorDataset(
        blocks=blocks,
        A=A,
        joint_names=list(K.ARM_JOINT_NAMES),
        joint_lower=lim[:, 0],
        joint_upper=lim[:, 1],
        duration=2.0,
        normalisation=ModalityNormalisation(Scenario()),
        return_blocks={k: -b for k, b in blocks.items()},
        A_return=-A,
        start_blocks=starts,
        return_start_blocks={k: b + blocks[k] for k, b in starts.items()},
    )


class BruteForce(RangeSearchImitation):
    """The same core with its kd-tree (and the neighbour list kept between ticks) replaced by
    a scan of every column; its local map kept while the scan's answer stays the same."""

    def __init__(self, dataset, rows, settings, scale):
        super().__init__(dataset, rows, settings, scale)
        if self.by_posture:  # the start postures the tree was built on, as a plain array
            self._starts = self.neighbour_list.points
        self._answers, self._last = 0, None

    def _changes(self) -> int:
        return self._answers

    def _neighbour_indices(self, e, posture=None):
        near = self.settings.neighbours
        if self.by_posture:
            d = np.linalg.norm(self._starts - np.asarray(posture)[None, :], axis=1)
        else:
            d = np.linalg.norm(self._SW - (self._w * e)[:, None], axis=0)
        if near.k_nearest > 0:
            k = min(int(near.k_nearest), self.N)
            idx = np.sort(np.argpartition(d, k - 1)[:k])
        else:
            idx = np.flatnonzero(d <= near.radius)
        if self._last is None or not np.array_equal(idx, self._last):
            self._answers, self._last = self._answers + 1, idx
        return idx


def _controller_with_inputs(controller, e_rng):
    """A context of ``controller`` with every input fixed: the sensed values near 0.5, their
    references a little away, every validity 1, no touch, nothing heard."""
    context = controller.CreateDefaultContext()
    for k in range(controller.num_input_ports()):
        port = controller.get_input_port(k)
        name = port.get_name()
        if name.endswith("_valid"):
            value = np.ones(port.size())
        elif name in ("touch", "touch_reference", "hearing"):
            value = np.zeros(port.size())
        elif name.endswith("_reference"):
            value = 0.5 + e_rng.normal(0, 0.02, port.size())
        else:
            value = 0.5 + e_rng.normal(0, 0.01, port.size())
        port.FixValue(context, value)
    return context


def _controller(variant: str, n: int) -> RangeSearchImitationController:
    rows = MEASURED[variant]
    visual = "fingertip" if "fingertip" in rows else "vision"
    return RangeSearchImitationController(
        synthetic_dataset(n), rows, Variant(variant).search, validity=[visual], hearing_size=13
    )


def _servo(n: int) -> LearnedServoController:
    """The learned servo over ``n`` synthetic columns, paced as the teacher at 60 beats a minute."""
    pace = TeacherPace(lateral_px_s=70.0, depth_mm_s=115.0, descent_mm=18.0)
    return LearnedServoController(
        synthetic_dataset(n), Variant("learned_servo").search, pace, period=0.05, send_period=0.05, start=0.0,
        held=[2], hearing_size=13,
    )  # fmt: skip


#: How far the posture moves between two control ticks in the update benchmarks (normalised
#: proprioception, all joints, Euclidean): the median step between the learned press's ticks
#: in a run (Mary at the paper's tempo, seed 0, N = 50: 0.0115). The kd-tree's neighbours are
#: kept while the posture stays near where they were found (imitation/neighbours.py) and the
#: local map while they stay the same, so a benchmark with the posture fixed would time only
#: the cheap ticks.
POSTURE_STEP = 0.0115


class PosturePath:
    """The ``proprioception`` input of ``controller`` in ``context`` moved by
    :data:`POSTURE_STEP` a call, in a direction that turns a little each call (a reach, not a
    jitter), kept within the babbled postures [0.2, 0.8] by reflection."""

    def __init__(self, controller, context, seed: int = 0):
        self._port = controller.GetInputPort("proprioception")
        self._context = context
        self._rng = np.random.default_rng(seed)
        self.q = np.array(self._port.Eval(context), dtype=float)
        self._u = self._rng.normal(size=self.q.size)
        self._u /= np.linalg.norm(self._u)

    def __call__(self) -> None:
        self._u += 0.3 * self._rng.normal(size=self.q.size)
        self._u /= np.linalg.norm(self._u)
        self.q += POSTURE_STEP * self._u
        low, high = self.q < 0.2, self.q > 0.8
        self.q[low], self.q[high] = 0.4 - self.q[low], 1.6 - self.q[high]
        np.clip(self.q, 0.2, 0.8, out=self.q)  # a start far outside: at the range's edge
        self._u[low | high] *= -1.0
        self._port.FixValue(self._context, self.q)


def update_samples(controller, context, update, repeats: int, move=None) -> np.ndarray:
    """Seconds of each of ``repeats`` calls of one discrete update callback of ``controller``
    (``move``, untimed, called before each: e.g. a :class:`PosturePath`)."""
    state = context.get_discrete_state().Clone()
    samples = np.empty(repeats)
    for i in range(repeats):
        if move is not None:
            move()
        t = time.perf_counter()
        update(context, state)
        samples[i] = time.perf_counter() - t
    return samples


def tick_kinds(controller, context, repeats: int) -> dict:
    """The learned controller's ticks along a :class:`PosturePath`, by what they did: "kept" (its
    k nearest the same), "refit" (they changed: the local map fitted again), "requery" (the
    kd-tree asked again); each kind's share of the ticks and median cost (us)."""
    kept = controller.core.neighbour_list if hasattr(controller, "core") else controller.servo.neighbour_list
    path, state = PosturePath(controller, context, seed=3), context.get_discrete_state().Clone()
    kinds: dict[str, list[float]] = {"kept": [], "refit": [], "requery": []}
    for _ in range(repeats):
        path()
        queries, changes = kept.queries, kept.changes
        t = time.perf_counter()
        controller.update(context, state)
        seconds = time.perf_counter() - t
        kind = "requery" if kept.queries > queries else "refit" if kept.changes > changes else "kept"
        kinds[kind].append(seconds)
    return {
        k: {"fraction": len(v) / repeats, "median_us": 1e6 * float(np.median(v)) if v else None}
        for k, v in kinds.items()
    }


def time_update(controller, context, update, repeats: int, move=None) -> float:
    """Median seconds of one discrete update callback of ``controller``."""
    return float(np.median(update_samples(controller, context, update, repeats, move)))


def _spin(stop) -> None:
    """A busy process: numpy work on one core until ``stop`` is set."""
    a = np.random.default_rng(0).random((200, 200))
    while not stop.is_set():
        a = np.tanh(a @ a.T / 200.0)


class BusyProcess:
    """Another process keeping one core busy while the ``with`` block runs (#21: the
    controller's update must have no tail when it shares the machine)."""

    def __enter__(self):
        context = multiprocessing.get_context("spawn")
        self._stop = context.Event()
        self._process = context.Process(target=_spin, args=(self._stop,), daemon=True)
        self._process.start()
        time.sleep(1.0)  # started and spinning
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._process.join(timeout=10)
        if self._process.is_alive():
            self._process.kill()


def _spread(samples: np.ndarray) -> dict:
    us = 1e6 * np.asarray(samples)
    return {"median_us": float(np.median(us)), "p90_us": float(np.percentile(us, 90)), "max_us": float(us.max())}


def bench_controller(Ns=(50, 1_000, 100_000, 1_000_000)) -> list[dict]:
    rows = []
    for variant in MEASURED:
        settings = Variant(variant).search
        active = MEASURED[variant]
        visual = "fingertip" if "fingertip" in active else "vision"
        for n in Ns:
            dataset = synthetic_dataset(n)
            tracemalloc.start()
            t = time.perf_counter()
            controller = RangeSearchImitationController(dataset, active, settings, validity=[visual], hearing_size=13)
            build = time.perf_counter() - t
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            context = _controller_with_inputs(controller, np.random.default_rng(1))
            repeats = 200 if (settings.neighbours.k_nearest > 0 or n <= 1000) else 5
            step = time_update(controller, context, controller.update, repeats, PosturePath(controller, context))
            searched = {m: r for m, r in active.items() if m != "touch" or settings.press.mode != "phase"}
            brute_core = BruteForce(dataset, searched, settings, scale=(dataset.duration / 2) / controller.period)
            controller.core, kd_core = brute_core, controller.core
            brute = time_update(controller, context, controller.update, repeats, PosturePath(controller, context))
            controller.core = kd_core
            posture = controller.GetInputPort("proprioception").Eval(context)
            e = controller.wanted_displacement(context)
            # Timed the same work: the two cores command the same at the path's last posture.
            near = posture if kd_core.by_posture else None
            ours, scanned = kd_core.command(e, posture=near).command, brute_core.command(e, posture=near).command
            if not np.allclose(ours, scanned, rtol=1e-9, atol=1e-12):
                raise RuntimeError(f"{variant} at N = {n}: the kd-tree's command {ours} is not the scan's {scanned}")
            neighbours = len(kd_core.neighbours(e, posture))
            rows.append(
                {
                    "variant": variant,
                    "N": n,
                    "columns": kd_core.N,
                    "neighbours": neighbours,
                    "step_kdtree_us": 1e6 * step,
                    "step_brute_us": 1e6 * brute,
                    "build_s": build,
                    "build_peak_traced_MB": peak / 1e6,
                }
            )
            print(rows[-1], flush=True)
    return rows


# ---------------------------------------------------------------------------- 3. diffik
def _diffik(visual: str):
    """The baseline's controller with fixed inputs (its aim ``visual``: fingertip or vision)."""
    scenario = Scenario()
    diffik = DiffIKImitationController(
        scenario, period=0.2, send_period=0.05, start=0.0, constrained=[2], visual=visual
    )
    context = diffik.CreateDefaultContext()
    diffik.GetInputPort("joint_positions").FixValue(context, np.deg2rad(scenario.arm.home_deg))
    diffik.GetInputPort(f"{visual}_reference").FixValue(context, [0.45, 0.62])
    diffik.GetInputPort(visual).FixValue(context, [0.48, 0.60])
    diffik.GetInputPort(f"{visual}_valid").FixValue(context, [1.0])
    diffik.GetInputPort("touch_reference").FixValue(context, [0.0])
    return diffik, context


def _side_by_side(a, b, rounds: int = 7, repeats: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Seconds of each update of ``a`` and of ``b`` ((system, context, update, move)),
    measured in alternating rounds so that both see the same machine."""
    times_a, times_b = [], []
    for _ in range(rounds):
        times_a.append(update_samples(*a[:3], repeats, *a[3:]))
        times_b.append(update_samples(*b[:3], repeats, *b[3:]))
    return np.concatenate(times_a), np.concatenate(times_b)


def bench_diffik(Ns=(50, 200, 1_000, 10_000), busy: bool = True) -> list[dict]:
    """One range-search update against one update of the DiffIK baseline, side by side (the
    same rounds), for the default variant and the former default against the baseline aiming
    the fingertip; each update's median,
    p90 and max, quiet and (``busy``) with another process keeping a core busy (#21)."""
    rows = []
    pairs = (("learned_servo", "fingertip"), ("learned_press", "fingertip"), ("knn20_fingertip", "fingertip"))
    for variant, visual in pairs:
        diffik, dctx = _diffik(visual)
        # Drake's solve alone, on the same task (our target and Jacobian computed beforehand).
        planner = diffik.planner
        q = np.deg2rad(Scenario().arm.home_deg)
        V, J, _ = planner.task(q, np.array([0.48, 0.60]), np.array([0.45, 0.62]), 0.0)
        samples = []
        for _ in range(300):
            t = time.perf_counter()
            DoDifferentialInverseKinematics(q, planner.v_zero, V, J, planner.params)
            samples.append(time.perf_counter() - t)
        solve_us = 1e6 * float(np.median(samples))
        for n in Ns:
            controller = _servo(n) if variant == "learned_servo" else _controller(variant, n)
            context = _controller_with_inputs(controller, np.random.default_rng(2))
            # Ours with its posture moving (what it keeps between ticks is then tested), DiffIK's
            # with its inputs fixed (it keeps nothing).
            path = PosturePath(controller, context)
            pair = ((controller, context, controller.update, path), (diffik, dctx, diffik.update, None))
            ours, theirs = _side_by_side(*pair)
            row = {
                "variant": variant,
                "diffik_aim": visual,
                "N": n,
                "range_search_us": 1e6 * float(np.median(ours)),
                "diffik_us": 1e6 * float(np.median(theirs)),
                "diffik_solve_only_us": solve_us,
                "ratio_range_over_diffik": float(np.median(ours) / np.median(theirs)),
                "target_ratio": 0.5,
                "quiet": {"range_search": _spread(ours), "diffik": _spread(theirs)},
            }
            if variant in ("learned_press", "learned_servo"):
                row["ticks"] = tick_kinds(controller, context, 600)
            if busy:
                with BusyProcess():
                    ours_busy, theirs_busy = _side_by_side(*pair)
                row["busy"] = {"range_search": _spread(ours_busy), "diffik": _spread(theirs_busy)}
                row["busy_p90_over_quiet_median"] = row["busy"]["range_search"]["p90_us"] / row["range_search_us"]
                row["target_busy_p90_over_quiet_median"] = 2.0
            rows.append(row)
            print(rows[-1], flush=True)
    return rows


# ----------------------------------------------------------------------------- 4. piano
def bench_piano(out: Path) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="piano_", dir=out))
    wall = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "drake_mmimit.cli", "piano", "--out", str(folder)], capture_output=True, text=True
    )
    wall = time.perf_counter() - wall
    if done.returncode != 0:
        raise RuntimeError(f"piano failed: {done.stderr[-2000:]}")
    explored = json.loads((folder / "exploration" / "exploration.json").read_text())
    demo = json.loads((folder / "demonstration" / "demonstration.json").read_text())
    result = json.loads((folder / "result.json").read_text())
    imitation_sim = result["control_ticks"] * Scenario().imitation.period
    phases = {
        "exploration": explored["simulated_seconds"] / explored["wall_seconds"],
        "demonstration": Scenario().demonstration.record_seconds() / demo["wall_seconds"],
        "imitation": imitation_sim / result["wall_seconds"],
    }
    return {
        "wall_s": wall,
        "target_s": 60.0,
        "sim_s_per_wall_s": phases,
        "success": result["success"],
        "notes_played": result["notes_played"],
        "out": str(folder),
    }


# --------------------------------------------------------------------------- 5. profile
CATEGORIES = (
    ("physics and Drake's C++ systems (AdvanceTo itself)", ("AdvanceTo",)),
    ("rendering (Eval of ports from Python: almost all the camera's image)", ("Eval",)),
    (
        "tracking (OpenCV optical flow, our tracker)",
        (
            "calcOpticalFlowPyrLK",
            "optical_flow.py",
            "hand_tracking.py",
            "goodFeaturesToTrack",
            "cvtColor",
            "inRange",
            "moments",
        ),
    ),
    ("skin and touch", ("tactile.py", "touch.py")),
    ("controller and search", ("controller.py", "search.py", "cKDTree", "pinv", "linalg")),
    ("arm interface and keyboard monitor", ("arm.py", "keyboard.py")),
)


def bench_profile(dataset: SensorimotorDataset, demonstration, scenario: Scenario) -> dict:
    profiler = cProfile.Profile()
    profiler.enable()
    imitate(dataset, demonstration, scenario, progress=False, record=False)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = sum(v[2] for v in stats.stats.values())  # tottime
    buckets = {name: 0.0 for name, _ in CATEGORIES}
    buckets["other Python"] = 0.0
    for (filename, _, function), (_, _, tottime, _, _) in stats.stats.items():
        label = f"{filename}:{function}"
        for name, keys in CATEGORIES:
            if any(k in label for k in keys):
                buckets[name] += tottime
                break
        else:
            buckets["other Python"] += tottime
    top = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:12]
    return {
        "total_s": total,
        "share": {k: v / total for k, v in buckets.items()},
        "seconds": buckets,
        "top": [
            {"function": f"{Path(f).name}:{line}({fn})", "tottime_s": v[2], "calls": v[1]} for (f, line, fn), v in top
        ],
    }
