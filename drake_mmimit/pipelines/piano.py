"""The paper's experiment in one run (paper III-A), what ``drake-mmimit piano`` does: the robot
babbles (or is given a dataset), watches the teacher play the piece (or is given a
demonstration), then plays it back; each phase writes its folder (exploration/, demonstration/)
and the imitation its files (:func:`~drake_mmimit.pipelines.imitation_files.write_imitation`).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from contextlib import AbstractContextManager
from pathlib import Path

from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.pipelines.demonstrate import record_demonstration, run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import babbling_segments, run_exploration, write_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.pipelines.imitation_files import write_imitation
from drake_mmimit.scenario import DumpScenario, Scenario


def needs_babbling(scenario: Scenario) -> bool:
    """The range search plays from what babbling learned; the model-based baseline needs none."""
    return scenario.imitation.controller != "diffik"


def explore_and_demonstrate(
    scenario: Scenario,
    out: Path,
    *,
    primitives: int,
    dataset: SensorimotorDataset | None = None,
    demonstration: Demonstration | None = None,
    executor: Executor | None = None,
    workers: int = 1,
    meshcat=None,
    say: Callable[[str], None] = print,
) -> tuple[SensorimotorDataset | None, Demonstration]:
    """The piano's first two phases, each skipped when its result is given: with ``executor``
    the demonstration runs beside the babbling (they are independent) and the babbling's
    segments side by side (``workers``: how many, for what is said)."""
    keys = " then ".join(scenario.demonstration.keys)
    pending = None
    if demonstration is None and executor is not None:
        say(f"2/3 demonstration: the teacher plays {keys} (in a worker, beside the babbling)")
        pending = executor.submit(
            record_demonstration, scenario_yaml=DumpScenario(scenario), out=str(out / "demonstration")
        )
    if dataset is None and not needs_babbling(scenario):
        say("1/3 exploration: none (the model-based baseline knows its arm from the plant's model)")
    elif dataset is None:
        segments = len(babbling_segments(scenario, primitives))
        where = f", {segments} segments on {workers} workers" if executor is not None and segments > 1 else ""
        say(f"1/3 exploration: babbling {primitives} primitives (seed {scenario.random_seed}{where})")
        run = run_exploration(scenario, primitives, meshcat=meshcat, executor=executor)
        write_exploration(run, out / "exploration")
        dataset = run.dataset
    if pending is not None:
        demonstration = pending.result()
    elif demonstration is None:
        say(f"2/3 demonstration: the teacher plays {keys}")
        demo_run = run_demonstration(scenario, meshcat=meshcat)
        write_demonstration(demo_run, out / "demonstration")
        demonstration = demo_run.demonstration
    return dataset, demonstration


def piano(
    scenario: Scenario,
    out: str | Path,
    *,
    primitives: int = 50,
    dataset: SensorimotorDataset | None = None,
    demonstration: Demonstration | None = None,
    workers: int = 1,
    make_executor: Callable[[int], AbstractContextManager[Executor]] | None = None,
    meshcat=None,
    variant: str | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Explores (``primitives`` babbling primitives, unless given a ``dataset`` or the
    model-based baseline plays), demonstrates (unless given a ``demonstration``) and imitates
    as ``scenario`` says, writing every phase into ``out``; returns the imitation's summary
    (:func:`~drake_mmimit.pipelines.imitation_files.write_imitation`'s). With ``workers`` > 1
    the first two phases run on ``make_executor(workers)`` (a process pool, as
    :func:`~drake_mmimit.experiments.sweep.MakeExecutor` makes); with a live ``meshcat``, all in
    this process, so that it shows every phase. ``variant``: the named variant applied, for
    what is said (``say``, a line at a time)."""
    out = Path(out)
    phases = {"primitives": primitives, "dataset": dataset, "demonstration": demonstration, "workers": workers}
    if meshcat is not None or workers == 1 or make_executor is None:
        dataset, demonstration = explore_and_demonstrate(scenario, out, meshcat=meshcat, say=say, **phases)
    else:
        with make_executor(workers) as pool:
            dataset, demonstration = explore_and_demonstrate(scenario, out, executor=pool, say=say, **phases)
    if needs_babbling(scenario):
        say(f"3/3 imitation ({variant or 'default'} variant)")
    else:
        say("3/3 imitation by the model-based baseline (DiffIK with the plant's model; it needs no babbling)")
    return write_imitation(imitate(dataset, demonstration, scenario, meshcat=meshcat), out)
