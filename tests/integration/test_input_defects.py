"""The last input defects (issue #16), one test per class, each through the Python API and
the CLI: a refused run leaves nothing behind; an object (pickled) field of a .npz is refused
by name; every input file goes through its loader before anything else reads it."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from drake_mmimit import cli
from drake_mmimit.errors import DatasetError, InputError
from drake_mmimit.experiments.success import run_success
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.scenario import LoadScenario, Scenario

pytestmark = pytest.mark.slow


def _demonstration() -> Demonstration:
    t = np.arange(10) * 0.2
    return Demonstration(
        times=t,
        vision=np.c_[0.3 + 0.01 * np.arange(10), np.full(10, 0.5)],
        touch=(np.arange(10) >= 5).astype(float),
        notes=["F4", "G4"],
        rate_hz=5.0,
        normalisation={"vision": {"kind": "image", "width": 320, "height": 240}},
    )


def _dataset() -> SensorimotorDataset:
    rng = np.random.default_rng(0)
    return SensorimotorDataset(
        blocks={"vision": rng.normal(size=(2, 6)), "touch": np.zeros((1, 6))},
        A=rng.normal(size=(3, 6)),
        joint_names=["a", "b", "c"],
        joint_lower=np.zeros(3),
        joint_upper=np.ones(3),
        duration=2.0,
        normalisation={"vision": {"kind": "image", "width": 320, "height": 240}},
    )


def _with_object_field(path, field):
    """Rewrites the .npz at ``path`` with ``field`` stored as an object array (pickled)."""
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays[field] = np.array(list(np.atleast_1d(arrays[field]).tolist()) + [None], dtype=object)
    np.savez(path, **arrays)
    return path


# ---------------------------------------------------------------- 1. a refused run leaves nothing
@pytest.mark.parametrize(
    "argv",
    [
        ["explore", "--primitives", "1", "--scenario", "{missing}"],
        ["explore", "--primitives", "1", "--scenario", "{bad}"],
        ["scene", "--scenario", "{bad}"],
        ["piano", "--dataset", "{missing}"],
        ["imitate", "--dataset", "{missing}", "--demonstration", "{missing}"],
        ["experiment", "success", "--repetitions", "1", "--demonstration", "{missing}"],
        ["experiment", "table1", "--demonstration", "{bad}"],
    ],
    ids=["explore-missing", "explore-bad", "scene-bad", "piano", "imitate", "success", "table1"],
)
def test_a_refused_cli_run_leaves_no_output_folder_behind(tmp_path, capsys, no_simulation, argv):
    bad = tmp_path / "bad.yaml"
    bad.write_text("exploration: {duration: fast}\n")
    names = {"missing": str(tmp_path / "missing.yaml"), "bad": str(bad)}
    out = tmp_path / "new" / "deeper"
    assert cli.main([a.format(**names) for a in argv] + ["--out", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "new").exists()


def test_a_refused_cli_run_keeps_a_folder_that_was_there_before(tmp_path, capsys, no_simulation):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert cli.main(["explore", "--primitives", "1", "--scenario", str(tmp_path / "no.yaml"), "--out", str(out)]) == 2
    assert (out / "keep.txt").read_text() == "mine"


@pytest.mark.parametrize("given", ["missing.npz", "text.npz"])
def test_a_refused_experiment_leaves_no_output_folder_behind_from_python(tmp_path, no_simulation, given):
    (tmp_path / "text.npz").write_text("not a demonstration")
    out = tmp_path / "new"
    with pytest.raises(InputError), ThreadPoolExecutor(1) as executor:
        run_success(
            Scenario(), repetitions=1, primitives=2, out=out, executor=executor, demonstration=str(tmp_path / given)
        )
    assert not out.exists()


def test_an_output_folder_under_a_file_is_refused_before_anything_is_created(tmp_path, capsys, no_simulation):
    (tmp_path / "file").write_text("x")
    assert cli.main(["scene", "--out", str(tmp_path / "file" / "sub")]) == 2
    assert "is a file" in capsys.readouterr().err


# ---------------------------------------------------------------- 2. object fields named
@pytest.mark.parametrize("field", ["times", "notes", "vision"])
def test_an_object_field_of_a_demonstration_is_refused_naming_the_field(tmp_path, capsys, field):
    path = _with_object_field(_demonstration().save(tmp_path / "d.npz"), field)
    with pytest.raises(DatasetError) as info:
        Demonstration.load(path)
    message = str(info.value)
    assert f"field {field} is an object array" in message and "\n" not in message
    argv = ["imitate", "--dataset", str(tmp_path / "none.npz"), "--demonstration", str(path)]
    _dataset().save(tmp_path / "none.npz")
    assert cli.main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert f"field {field} is an object array" in capsys.readouterr().err


@pytest.mark.parametrize("field", ["A", "joint_names", "block_0", "valid"])
def test_an_object_field_of_a_dataset_is_refused_naming_the_field(tmp_path, capsys, field):
    path = _with_object_field(_dataset().save(tmp_path / "s.npz"), field)
    with pytest.raises(DatasetError, match=f"field {field} is an object array"):
        SensorimotorDataset.load(path)
    assert cli.main(["piano", "--dataset", str(path), "--out", str(tmp_path / "o")]) == 2
    assert f"field {field} is an object array" in capsys.readouterr().err


# ---------------------------------------------------------------- 3. files through their loader first
@pytest.mark.parametrize("experiment", ["success", "table1", "inference", "primitives"])
@pytest.mark.parametrize("given", ["nope.npz", "text.npz", "folder"])
def test_every_experiment_refuses_a_bad_demonstration_file_in_one_line(
    tmp_path, capsys, no_simulation, experiment, given
):
    (tmp_path / "text.npz").write_text("not a demonstration")
    (tmp_path / "folder").mkdir()
    argv = ["experiment", experiment, "--repetitions", "1", "--demonstration", str(tmp_path / given)]
    assert cli.main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "demonstration file" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_datasets_option_naming_a_file_is_refused_in_one_line(tmp_path, capsys, no_simulation):
    (tmp_path / "cache").write_text("a file")
    argv = ["experiment", "success", "--repetitions", "1", "--datasets", str(tmp_path / "cache")]
    assert cli.main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert "--datasets" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_the_scenario_loader_still_refuses_first(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        LoadScenario(filename=tmp_path / "nope.yaml")
