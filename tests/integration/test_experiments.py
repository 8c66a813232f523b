"""The paper's experiments as sweeps (issue #9, must-show 4 and 5): the same repetitions on
a Dask cluster as on local processes, and a killed sweep resumed without recomputing what
it had finished. Small: 3 primitives of 0.5 s and a one-key demonstration of 2.8 s."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.experiments.success import run_success
from drake_mmimit.experiments.sweep import MakeExecutor
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import LoadScenario

pytestmark = pytest.mark.slow

TINY = Path(__file__).resolve().parent.parent / "data" / "tiny_experiment.yaml"


@pytest.fixture(scope="module")
def demonstration(tmp_path_factory) -> str:
    folder = tmp_path_factory.mktemp("demonstration")
    write_demonstration(run_demonstration(LoadScenario(filename=TINY), progress=False), folder)
    return str(folder / "demonstration.npz")


def _trials(out: Path) -> dict[str, dict]:
    """Each repetition's result without its wall time (the one thing that may differ)."""
    found = {}
    for path in sorted((out / "trials").glob("*.json")):
        result = json.loads(path.read_text())
        result.pop("wall_seconds")
        found[path.stem] = result
    return found


def test_a_babbled_prefix_is_bit_for_bit_the_shorter_babbling():
    scenario = LoadScenario(filename=TINY)
    longer = run_exploration(scenario, 3, progress=False).dataset.first(2)
    shorter = run_exploration(scenario, 2, progress=False).dataset
    for name in shorter.modalities:
        assert (longer.blocks[name] == shorter.blocks[name]).all()
        assert (longer.return_blocks[name] == shorter.return_blocks[name]).all()
    assert (longer.A == shorter.A).all() and (longer.valid == shorter.valid).all()


def test_a_success_experiment_on_a_dask_local_cluster_gives_the_process_pools_repetitions(tmp_path, demonstration):
    distributed = pytest.importorskip("distributed")
    scenario = LoadScenario(filename=TINY)
    kwargs = {"repetitions": 3, "primitives": 3, "demonstration": demonstration, "progress": False}
    with MakeExecutor(workers=2) as pool:
        local = run_success(scenario, out=tmp_path / "pool", executor=pool, **kwargs)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with MakeExecutor(dask=cluster.scheduler_address) as executor:
            on_dask = run_success(scenario, out=tmp_path / "dask", executor=executor, **kwargs)
    assert len(_trials(tmp_path / "pool")) == 3
    assert _trials(tmp_path / "dask") == _trials(tmp_path / "pool")
    assert on_dask["successes"] == local["successes"] and on_dask["wilson95"] == local["wilson95"]
    assert (tmp_path / "dask" / "success.csv").read_text() == (tmp_path / "pool" / "success.csv").read_text()


def test_a_killed_sweep_resumes_with_the_same_table_and_its_finished_repetition_not_recomputed(tmp_path, demonstration):
    datasets = tmp_path / "datasets"
    common = ["--repetitions", "3", "--primitives", "3", "--scenario", str(TINY)]
    common += ["--demonstration", demonstration, "--datasets", str(datasets)]
    whole = tmp_path / "whole"
    assert (
        subprocess.run(
            [
                sys.executable,
                "-m",
                "drake_mmimit.cli",
                "experiment",
                "success",
                *common,
                "--workers",
                "2",
                "--out",
                str(whole),
            ],
            capture_output=True,
        ).returncode
        == 0
    )
    killed = tmp_path / "killed"
    command = [sys.executable, "-m", "drake_mmimit.cli", "experiment", "success", *common, "--out", str(killed)]
    run = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    while not list((killed / "trials").glob("*.json")) if (killed / "trials").is_dir() else True:
        assert run.poll() is None and time.monotonic() < deadline, "the sweep ended before its first repetition"
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    finished = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in (killed / "trials").glob("*.json")}
    assert 1 <= len(finished) < 3 and not (killed / "success.csv").exists()
    assert subprocess.run(command, capture_output=True).returncode == 0
    for name, (mtime, data) in finished.items():
        path = killed / "trials" / name
        assert path.stat().st_mtime_ns == mtime and path.read_bytes() == data  # loaded, not recomputed
    assert (killed / "success.csv").read_text() == (whole / "success.csv").read_text()
    assert (killed / "success.md").read_text() == (whole / "success.md").read_text()


def test_the_diffik_baseline_plays_the_demonstrated_note_with_the_held_joint_still():
    scenario = LoadScenario(filename=TINY)
    # A key held long enough for the baseline to reach it: its pad descends at most 3 cm/s
    # (issue #14), 3.35 cm from above the keys to its press depth, while the tiny scenario's
    # teacher holds its key down for about half a second.
    scenario.demonstration.hold_s, scenario.demonstration.points = 1.5, 18
    demonstration = run_demonstration(scenario, progress=False).demonstration
    scenario.imitation.controller = "diffik"
    result = imitate(None, demonstration, scenario, progress=False, record=False)
    assert "F4" in result.notes_played and result.score.note_accurate, result.score.verdict()
    assert max(result.constrained_deviation_deg) < 5.0
    assert result.void_searches == 0 and not result.neighbours.any()


def test_a_demonstration_per_repetition_is_each_repetitions_own_and_the_results_say_so(tmp_path):
    """#15: with a varying teacher each repetition records its own demonstration (its seed's
    path and timing, tracked afresh); the experiment's files say which demonstrations ran."""
    scenario = LoadScenario(filename=TINY)
    scenario.demonstration.vary = True
    scenario.imitation.controller = "diffik"
    with MakeExecutor(workers=1) as pool:
        summary = run_success(scenario, repetitions=2, primitives=3, out=tmp_path, executor=pool, progress=False)
    assert summary["demonstrations"] == "one per repetition"
    trials = _trials(tmp_path)
    assert [t["demonstration"] for t in trials.values()] == ["its own (seed 0)", "its own (seed 1)"]
    windows = [[w["window_s"] for w in t["strict"]["windows"]] for t in trials.values()]
    assert windows[0] != windows[1]  # the teacher pressed at other moments
    assert "Demonstrations: one per repetition" in (tmp_path / "success.md").read_text()
    with pytest.raises(ConfigError, match="--demonstration: expected none"):
        run_success(scenario, repetitions=1, primitives=3, out=tmp_path / "x", executor=pool, demonstration=str(TINY))
