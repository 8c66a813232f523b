"""What one repetition of the paper's experiments runs in a worker (section III): a babbling
run for its seed (cached) and an imitation of the demonstration with it.

A repetition's seed is the scenario's ``random_seed``: a new exploration (new primitives)
and its own trial noise (``scenario.noise``, on by default: with it all at 0 a repetition
of the model-based baseline, which babbles nothing, would repeat the same run), and with
``demonstration.vary`` its own demonstration. Explorations are cached on disk by the part of the scenario that
shapes them (everything but the demonstration and the imitation) and the seed, in
``<cache>/<key>/seed<k>_n<N>/``; a cached run of N' >= N primitives serves N by its first N
columns (:meth:`SensorimotorDataset.first`: the same numbers, bit for bit, as babbling only
N), so Table I's N = 20 and N = 50 and the learning curve share one run per seed.

Specs and results are plain JSON (they cross process and machine boundaries).
"""

from __future__ import annotations

import copy
import hashlib
import re
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drake_mmimit.bounds import MAX_REPETITIONS, check_at_most
from drake_mmimit.errors import ConfigError
from drake_mmimit.experiments.sweep import RunSweep, Trial, check_config
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import check_folder, check_output_dir, ensure_output_dir
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import run_exploration, write_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import (
    DemonstrationConfig,
    DumpScenario,
    ImitationConfig,
    LoadScenario,
    Scenario,
)


def exploration_key(scenario: Scenario) -> str:
    """A short hash of what shapes an exploration: the scenario without its seed, its
    demonstration and its imitation settings."""
    shaped = copy.deepcopy(scenario)
    shaped.random_seed = 0
    shaped.demonstration = DemonstrationConfig()
    shaped.imitation = ImitationConfig()
    return hashlib.sha256(DumpScenario(shaped).encode()).hexdigest()[:12]


class ExplorationCache:
    """Babbling runs on disk, one folder per (scenario, seed, N) (see the module doc)."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)

    def folder_for(self, scenario: Scenario, seed: int, n: int) -> Path:
        return self.folder / exploration_key(scenario) / f"seed{seed}_n{n}"

    def find(self, scenario: Scenario, seed: int, n: int) -> Path | None:
        """The dataset.npz of the smallest cached run of this seed with at least n primitives."""
        root = self.folder / exploration_key(scenario)
        best = None
        for path in root.glob(f"seed{seed}_n*/dataset.npz") if root.is_dir() else []:
            m = re.fullmatch(rf"seed{seed}_n(\d+)", path.parent.name)
            if m and int(m.group(1)) >= n and (best is None or int(m.group(1)) < best[0]):
                best = (int(m.group(1)), path)
        return None if best is None else best[1]

    def load(self, scenario: Scenario, seed: int, n: int) -> SensorimotorDataset:
        path = self.find(scenario, seed, n)
        if path is None:
            raise FileNotFoundError(f"no cached exploration of seed {seed} with >= {n} primitives in {self.folder}")
        dataset = SensorimotorDataset.load(path)
        return dataset if dataset.N == n else dataset.first(n)


def explore_trial(spec: dict) -> dict:
    """Babbles ``spec["n"]`` primitives with seed ``spec["seed"]`` into the cache (unless a
    long enough run is there); writes its folder (dataset.npz, Fig. 2, Fig. 4 with the
    demonstrated trajectory in black when ``spec["demonstrated_px"]`` is given)."""
    scenario = LoadScenario(data=spec["scenario_yaml"])
    scenario.random_seed = int(spec["seed"])
    cache = ExplorationCache(spec["cache"])
    found = cache.find(scenario, scenario.random_seed, int(spec["n"]))
    if found is not None:
        return {"dataset": str(found), "explored": False}
    run = run_exploration(scenario, int(spec["n"]), progress=False)
    demonstrated = spec.get("demonstrated_px")
    summary = write_exploration(
        run,
        cache.folder_for(scenario, scenario.random_seed, int(spec["n"])),
        demonstrated_px=None if demonstrated is None else np.asarray(demonstrated, float),
    )
    return {"dataset": summary["files"]["dataset"], "explored": True, "wall_seconds": summary["wall_seconds"]}


#: a trial's ``demonstration`` when each repetition records its own (a varying teacher)
PER_REPETITION = "one per repetition"


def imitation_trial(spec: dict) -> dict:
    """One imitation (record off): the scenario ``spec["scenario_yaml"]`` with seed
    ``spec["seed"]``, the demonstration ``spec["demonstration"]``, and (for the range
    search) the cached exploration of that seed cut to ``spec["n"]`` primitives. Returns the
    result's summary with its per-tick series (for the figures)."""
    scenario = LoadScenario(data=spec["scenario_yaml"])
    scenario.random_seed = int(spec["seed"])
    if spec["demonstration"] == PER_REPETITION:  # the teacher plays again, seen afresh
        demonstration = run_demonstration(scenario, progress=False).demonstration
    else:
        demonstration = Demonstration.load(spec["demonstration"])
    dataset = None
    if spec.get("n"):
        dataset = ExplorationCache(spec["cache"]).load(scenario, scenario.random_seed, int(spec["n"]))
    result = imitate(dataset, demonstration, scenario, progress=False, record=False)
    summary = result.summary()
    summary["series"] = {
        "times": result.times.tolist(),
        "executed": {m: v.tolist() for m, v in result.executed.items()},
        "reference": {m: v.tolist() for m, v in result.reference.items()},
        "vision_error_px": result.vision_error_px().tolist(),
    }
    if result.inferred_touch is not None:
        summary["series"]["inferred_touch"] = result.inferred_touch.tolist()
    own = spec["demonstration"] == PER_REPETITION
    summary["demonstration"] = f"its own (seed {scenario.random_seed})" if own else "shared"
    return {**summary, "seed": scenario.random_seed, "n": spec.get("n")}


def demonstration_for(scenario: Scenario, out: Path, given: str | None, *, progress: bool = True) -> Path:
    """The demonstration the repetitions imitate: ``given`` (a demonstration.npz), or the
    one recorded in ``out/demonstration`` (simulated once, reused on a rerun)."""
    if given is not None:
        return Path(given)  # StartRepetitions has loaded it (refused there if malformed)
    path = out / "demonstration" / "demonstration.npz"
    if not path.is_file():
        write_demonstration(run_demonstration(scenario, progress=progress), path.parent)
    return path


def file_digest(path: str | Path) -> str:
    """sha256 of a file's bytes (identifies a demonstration in an experiment's config)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def explore_all(
    scenario: Scenario,
    seeds: dict[int, int],
    cache: ExplorationCache,
    executor: Executor,
    *,
    demonstrated_px: np.ndarray | None = None,
    progress: bool = True,
) -> None:
    """Makes sure the cache holds, for each seed, a run of at least ``seeds[seed]``
    primitives, babbling the missing ones on ``executor`` (each written as it finishes)."""
    yaml = DumpScenario(scenario)
    missing = {s: n for s, n in seeds.items() if cache.find(scenario, s, n) is None}
    if not missing:
        return
    px = None if demonstrated_px is None else np.asarray(demonstrated_px, float).tolist()
    jobs = [
        executor.submit(
            explore_trial,
            {"scenario_yaml": yaml, "seed": s, "n": n, "cache": str(cache.folder), "demonstrated_px": px},
        )
        for s, n in sorted(missing.items())
    ]
    for job in tqdm(as_completed(jobs), total=len(jobs), desc="explorations", unit="run", disable=not progress):
        job.result()


def check_repetitions(repetitions: int) -> int:
    if int(repetitions) != repetitions or repetitions < 1:
        raise ConfigError(f"repetitions: expected a whole number >= 1, got {repetitions!r}")
    check_at_most("repetitions", repetitions, MAX_REPETITIONS, "repetitions", "each babbles and imitates anew")
    return int(repetitions)


@dataclass
class Repetitions:
    """An experiment's folder, checked and ready: its configuration (recorded in
    ``OUT/experiment.json``), the demonstration, the seeds and the exploration cache."""

    out: Path
    config: dict
    demonstration_path: Path
    demonstration: Demonstration
    seeds: list[int]
    cache: ExplorationCache

    def trials(self, scenario: Scenario, n: int | None, prefix: str = "") -> list[Trial]:
        """One imitation trial per seed, keyed ``<prefix>seed<k>``, with ``scenario`` and the
        first ``n`` primitives of that seed's babbling (none for the model-based controller)."""
        yaml = DumpScenario(scenario)
        n = None if scenario.imitation.controller == "diffik" else n
        common = {"scenario_yaml": yaml, "n": n, "cache": str(self.cache.folder)}
        common["demonstration"] = PER_REPETITION if scenario.demonstration.vary else str(self.demonstration_path)
        return [Trial(f"{prefix}seed{s}", {**common, "seed": s}) for s in self.seeds]

    def imitate(self, name: str, trials: list[Trial], executor: Executor, *, progress: bool = True) -> dict[str, dict]:
        """Runs (or loads) the trials in ``OUT/trials``; their results by key."""
        return RunSweep(name, self.config, trials, imitation_trial, self.out, executor, progress=progress)

    def explore(self, scenario: Scenario, n: int, executor: Executor, *, progress: bool = True) -> None:
        """Every seed's babbling of at least n primitives, in the cache (Fig. 4 of each with
        the demonstrated trajectory)."""
        demo = self.demonstration
        size = demo.image_size or (scenario.eye.camera.width, scenario.eye.camera.height)
        explore_all(
            scenario,
            {s: n for s in self.seeds},
            self.cache,
            executor,
            demonstrated_px=demo.vision * np.asarray(size, float),
            progress=progress,
        )


def StartRepetitions(
    name: str,
    scenario: Scenario,
    config: dict,
    *,
    repetitions: int,
    out: str | Path,
    datasets: str | Path | None,
    demonstration: str | None,
    progress: bool = True,
) -> Repetitions:
    """Checks the input (before any simulation), refuses a folder of another configuration
    (the scenario, the demonstration and ``config``), then gets the demonstration
    (``demonstration`` or simulated once in ``out``)."""
    repetitions = check_repetitions(repetitions)
    if demonstration is not None and scenario.demonstration.vary:
        raise ConfigError("--demonstration: expected none with a demonstration per repetition (each records its own)")
    # Every input file goes through its loader first, and the folders are checked before
    # anything is created: a refused experiment leaves nothing behind.
    if demonstration is not None:
        Demonstration.load(demonstration)
    check_output_dir(out)
    if datasets is not None:
        check_folder(datasets, "--datasets")
    out = ensure_output_dir(out)
    config = {
        "scenario_yaml": DumpScenario(scenario),
        **config,
        "demonstration": file_digest(demonstration) if demonstration else "simulated from the scenario",
        "demonstrations": PER_REPETITION if scenario.demonstration.vary else "one, shared by every repetition",
    }
    check_config(out, name, config)
    path = demonstration_for(scenario, out, demonstration, progress=progress)
    return Repetitions(
        out=out,
        config=config,
        demonstration_path=path,
        demonstration=Demonstration.load(path),
        seeds=[scenario.random_seed + k for k in range(repetitions)],
        cache=ExplorationCache(datasets if datasets is not None else out / "datasets"),
    )
