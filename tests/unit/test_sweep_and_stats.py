"""The experiment harness's pure parts (issue #9): the Wilson interval, Table I's
median[25th; 75th], a dataset's first N primitives, and resumable sweeps on any Executor."""

import json
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError, DatasetError, InputFileError, OutputPathError
from drake_mmimit.experiments.report import write_report
from drake_mmimit.experiments.stats import format_median_iqr, median_iqr, wilson_interval
from drake_mmimit.experiments.sweep import MakeExecutor, RunSweep, Trial
from drake_mmimit.exploration.dataset import SensorimotorDataset


def test_wilson_interval_matches_the_textbook_values_and_stays_in_0_1():
    lo, hi = wilson_interval(45, 50)  # the paper's 45/50
    assert lo == pytest.approx(0.7864, abs=1e-4) and hi == pytest.approx(0.9565, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 10)[1] == pytest.approx(0.2775, abs=1e-4)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_median_iqr_is_the_papers_median_25th_75th():
    m = median_iqr([1, 2, 3, 4, 5])
    assert m == (3.0, 2.0, 4.0)
    assert format_median_iqr((0.34, 0.17, 0.4)) == "0.34[0.17; 0.40]"


def _dataset(n: int) -> SensorimotorDataset:
    rng = np.random.default_rng(0)
    return SensorimotorDataset(
        blocks={"vision": rng.random((2, n)), "touch": rng.random((1, n))},
        A=rng.random((3, n)),
        joint_names=["a", "b", "c"],
        joint_lower=-np.ones(3),
        joint_upper=np.ones(3),
        duration=2.0,
        return_blocks={"vision": rng.random((2, n)), "touch": rng.random((1, n))},
        A_return=rng.random((3, n)),
        provenance=[{"seed": 4, "n": n}],
    )


def test_the_first_n_primitives_are_the_first_n_columns_and_their_returns():
    dut = _dataset(6)
    first = dut.first(4)
    assert first.N == 4 and first.A_return.shape == (3, 4)
    assert np.array_equal(first.A, dut.A[:, :4]) and np.array_equal(first.blocks["touch"], dut.blocks["touch"][:, :4])
    assert np.array_equal(first.return_blocks["vision"], dut.return_blocks["vision"][:, :4])
    assert first.provenance[0] == {"seed": 4, "n": 4, "first_of": 6}
    with pytest.raises(DatasetError, match="n: expected"):
        dut.first(7)


CALLS = []
LOCK = threading.Lock()


def _square(spec: dict) -> dict:
    with LOCK:
        CALLS.append(spec["x"])
    return {"y": spec["x"] ** 2}


def test_a_sweep_writes_each_trial_and_a_rerun_loads_instead_of_recomputing(tmp_path):
    CALLS.clear()
    trials = [Trial(f"x{x}", {"x": x}) for x in range(4)]
    with ThreadPoolExecutor(2) as pool:
        first = RunSweep("squares", {"power": 2}, trials[:2], _square, tmp_path, pool, progress=False)
        assert sorted(CALLS) == [0, 1]
        every = RunSweep("squares", {"power": 2}, trials, _square, tmp_path, pool, progress=False)
    assert sorted(CALLS) == [0, 1, 2, 3]  # 0 and 1 were loaded, not run again
    assert [r["y"] for r in every.values()] == [0, 1, 4, 9] and every["x1"] == first["x1"]
    assert json.loads((tmp_path / "trials" / "x3.json").read_text()) == {"y": 9, "key": "x3"}


def test_a_folder_holding_another_configuration_is_refused_naming_what_differs(tmp_path):
    with ThreadPoolExecutor(1) as pool:
        RunSweep("squares", {"power": 2}, [Trial("x1", {"x": 1})], _square, tmp_path, pool, progress=False)
        with pytest.raises(OutputPathError, match="another configuration.*power"):
            RunSweep("squares", {"power": 3}, [Trial("x1", {"x": 1})], _square, tmp_path, pool, progress=False)
        with pytest.raises(OutputPathError, match="experiment"):
            RunSweep("cubes", {"power": 2}, [Trial("x1", {"x": 1})], _square, tmp_path, pool, progress=False)


def test_a_dask_address_that_does_not_answer_is_one_line_naming_it():
    with pytest.raises(ConfigError, match="no Dask scheduler answers at 'tcp://127.0.0.1:9'"):
        with MakeExecutor(dask="tcp://127.0.0.1:9", timeout_s=1.0):
            pass
    with pytest.raises(ConfigError, match="workers"):
        with MakeExecutor(workers=0):
            pass


def test_the_report_reads_the_experiments_summaries_and_names_a_missing_folder(tmp_path):
    (tmp_path / "success").mkdir()
    summary = {"controller": "diffik", "primitives": None, "successes": 3, "repetitions": 4, "rate": 0.75}
    summary.update({"wilson95": list(wilson_interval(3, 4)), "clean_successes": 1})
    (tmp_path / "success" / "success.json").write_text(json.dumps(summary))
    report = write_report(tmp_path)
    # A summary from before the strict score has no strict column to show ("-"), nor one from
    # before the beat (#23) its on-the-beat count and onset error.
    assert "| success | diffik | - | - | - | - | - | - | 3/4 (75%) |" in report["text"]
    assert (tmp_path / "results.md").read_text() == report["text"]
    summary.update({"note_accurate": 1, "note_accurate_wilson95": list(wilson_interval(1, 4)), "pooled_tick_f1": 0.5})
    (tmp_path / "success" / "success.json").write_text(json.dumps(summary))
    lo, hi = wilson_interval(1, 4)
    text = write_report(tmp_path)["text"]
    assert f"| success | diffik | - | 1/4 ({100 * lo:.0f}-{100 * hi:.0f}%) | - | - | 0.50 | - | 3/4 (75%) |" in text
    summary.update({"on_the_beat": 1, "median_onset_error_s": 0.12})
    (tmp_path / "success" / "success.json").write_text(json.dumps(summary))
    text = write_report(tmp_path)["text"]
    row = f"| success | diffik | - | 1/4 ({100 * lo:.0f}-{100 * hi:.0f}%) | 1/4 | +0.12 s | 0.50 | - | 3/4 (75%) |"
    assert row in text
    with pytest.raises(InputFileError, match="not a folder"):
        write_report(tmp_path / "missing")
