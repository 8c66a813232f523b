"""Actuation primitives (Eq. 1, 6) and the dataset's files (issue #4, items 4 and bad input)."""

import zipfile

import numpy as np
import pytest

from drake_mmimit.errors import DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives


def _dataset(n=6, seed=0):
    rng = np.random.default_rng(seed)
    return SensorimotorDataset(
        blocks={
            "proprioception": rng.normal(size=(3, n)),
            "vision": rng.normal(size=(2, n)),
            "touch": rng.integers(-1, 2, (1, n)),
        },
        A=rng.normal(size=(3, n)),
        joint_names=["a", "b", "c"],
        joint_lower=[-1, -1, -1],
        joint_upper=[1, 1, 1],
        duration=2.0,
        normalisation={"vision": {"kind": "image", "width": 320, "height": 240}},
        return_blocks={
            "proprioception": rng.normal(size=(3, n)),
            "vision": rng.normal(size=(2, n)),
            "touch": np.zeros((1, n)),
        },
        A_return=rng.normal(size=(3, n)),
        provenance=[{"seed": seed, "n": n}],
        start_blocks={"proprioception": rng.random((3, n)), "vision": rng.random((2, n)), "touch": np.zeros((1, n))},
        return_start_blocks={
            "proprioception": rng.random((3, n)),
            "vision": rng.random((2, n)),
            "touch": np.zeros((1, n)),
        },
    )


def _saved_arrays(tmp_path):
    """A saved dataset's path and its raw arrays, to tamper with."""
    path = _dataset().save(tmp_path / "d.npz")
    with np.load(path, allow_pickle=False) as npz:
        return path, {k: npz[k] for k in npz.files}


def test_primitives_follow_eq_1():
    dut = ActuationPrimitives(np.array([[1.0, -2.0], [0.5, 0.25]]), duration=2.0, start=0.2)
    np.testing.assert_array_equal(dut.command(0.1), [0, 0])
    np.testing.assert_array_equal(dut.command(0.2), [1.0, -2.0])
    np.testing.assert_array_equal(dut.command(1.19), [1.0, -2.0])
    np.testing.assert_array_equal(dut.command(1.2), [-1.0, 2.0])
    np.testing.assert_array_equal(dut.command(2.2), [0.5, 0.25])
    np.testing.assert_array_equal(dut.command(3.7), [-0.5, -0.25])
    np.testing.assert_array_equal(dut.command(4.2), [0, 0])
    np.testing.assert_array_equal(dut.A, [[1.0, 0.5], [-2.0, 0.25]])
    np.testing.assert_allclose(dut.start_times, [0.2, 2.2])


def test_sampled_magnitudes_lie_in_their_ranges_and_repeat_with_the_seed():
    vmin, vmax = [-1.0, 0.0, 2.0], [1.0, 0.5, 2.0]
    a = ActuationPrimitives.sample(200, vmin, vmax, 1.0, np.random.default_rng(4))
    b = ActuationPrimitives.sample(200, vmin, vmax, 1.0, np.random.default_rng(4))
    assert np.array_equal(a.magnitudes, b.magnitudes)
    assert np.all(a.magnitudes >= vmin) and np.all(a.magnitudes <= vmax)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(n=5, vmin=[1.0, 0.0], vmax=[0.0, 1.0], duration=1.0), "vmin[0]"),
        (dict(n=0, vmin=[0.0], vmax=[1.0], duration=1.0), "n_primitives"),
        (dict(n=5, vmin=[0.0], vmax=[1.0], duration=0.0), "duration"),
        (dict(n=5, vmin=[0.0], vmax=[1.0, 2.0], duration=1.0), "vmin/vmax"),
    ],
)
def test_bad_primitive_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError) as info:
        ActuationPrimitives.sample(rng=np.random.default_rng(0), **kwargs)
    assert field in str(info.value) and "\n" not in str(info.value)


def test_S_stacks_the_chosen_blocks_as_eq_5():
    d = _dataset()
    np.testing.assert_array_equal(d.S(["vision", "touch"]), np.vstack([d.blocks["vision"], d.blocks["touch"]]))
    assert d.S().shape == (6, 6) and d.S(include_return=True).shape == (6, 12)
    assert d.rows("vision") == slice(3, 5)
    with pytest.raises(DatasetError, match="modalities"):
        d.S(["smell"])


def test_save_then_load_gives_an_equal_dataset(tmp_path):
    d = _dataset()
    loaded = SensorimotorDataset.load(d.save(tmp_path / "d.npz"))
    assert loaded.equals(d)
    with np.load(tmp_path / "d.npz", allow_pickle=False) as npz:  # no pickled objects inside
        assert "A" in npz.files


def test_where_each_stroke_started_is_kept_through_saving_slicing_and_joining(tmp_path):
    d = _dataset(n=6)
    assert d.starts(["vision"]).shape == (2, 6) and d.starts(include_return=True).shape == (6, 12)
    assert np.array_equal(d.first(4).starts(include_return=True)[:, :4], d.starts()[:, :4])
    both = SensorimotorDataset.concatenate([d.first(3), d.first(6)], provenance=[{}])
    assert np.array_equal(both.starts()[:, 3:], d.starts()) and both.has_starts
    assert np.array_equal(d.merge(d).starts()[:, 6:], d.starts())
    assert SensorimotorDataset.load(d.save(tmp_path / "d.npz")).equals(d)
    bare = _dataset()
    bare.start_blocks, bare.return_start_blocks = {}, {}
    with pytest.raises(DatasetError, match="start_blocks: the dataset does not record"):
        bare.starts()
    assert not d.merge(bare).has_starts  # kept only when both record them


def test_a_truncated_file_gives_a_clear_error(tmp_path):
    path = _dataset().save(tmp_path / "d.npz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match="truncated"):
        SensorimotorDataset.load(path)


def test_another_schema_version_gives_a_clear_error(tmp_path):
    path, arrays = _saved_arrays(tmp_path)
    arrays["schema_version"] = np.array(99)
    np.savez(path, **arrays)
    with pytest.raises(DatasetError, match="schema_version: expected 3, got 99"):
        SensorimotorDataset.load(path)
    arrays["schema_version"] = np.array(2)
    np.savez(path, **arrays)
    with pytest.raises(DatasetError, match="expected 3, got 2 .written before datasets kept where each stroke"):
        SensorimotorDataset.load(path)


def test_nan_and_mismatched_columns_give_clear_errors(tmp_path):
    path, arrays = _saved_arrays(tmp_path)
    nan = dict(arrays)
    nan["block_1"] = nan["block_1"].copy()
    nan["block_1"][0, 2] = np.nan
    np.savez(tmp_path / "nan.npz", **nan)
    with pytest.raises(DatasetError, match=r"blocks\['vision'\]: contains NaN"):
        SensorimotorDataset.load(tmp_path / "nan.npz")
    cut = dict(arrays)
    cut["block_0"] = cut["block_0"][:, :4]
    np.savez(tmp_path / "cut.npz", **cut)
    with pytest.raises(DatasetError, match=r"blocks\['proprioception'\]: expected 6 columns"):
        SensorimotorDataset.load(tmp_path / "cut.npz")


def test_an_interrupted_save_leaves_the_previous_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "d.npz"
    first = _dataset(seed=1)
    first.save(path)

    def crash(f, **arrays):
        with zipfile.ZipFile(f, "w") as z:
            z.writestr("A.npy", b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", crash)
    with pytest.raises(KeyboardInterrupt):
        _dataset(seed=2).save(path)
    monkeypatch.undo()
    assert SensorimotorDataset.load(path).equals(first)
    assert [p.name for p in tmp_path.iterdir()] == ["d.npz"]  # no temporary left behind


def test_merge_concatenates_columns_of_the_same_robot():
    a, b = _dataset(4, seed=1), _dataset(3, seed=2)
    m = a.merge(b)
    assert m.N == 7 and m.A_return.shape == (3, 7)
    np.testing.assert_array_equal(m.S()[:, 4:], b.S())
    assert [p["seed"] for p in m.provenance] == [1, 2]
    other = _dataset(3)
    other.joint_names = ["x", "y", "z"]
    with pytest.raises(DatasetError, match="joint_names"):
        a.merge(other)


def test_merge_keeps_where_the_strokes_started_only_when_both_record_it_alike():
    def with_starts(d, returns=True):
        d.start_blocks = {n: b + 1.0 for n, b in d.blocks.items()}
        d.return_start_blocks = {n: b - 1.0 for n, b in d.return_blocks.items()} if returns else {}
        return d

    a, b = with_starts(_dataset(4, seed=1)), with_starts(_dataset(3, seed=2))
    m = a.merge(b)
    assert m.has_starts and m.return_start_blocks.keys() == a.return_start_blocks.keys()
    for n in a.modalities:
        np.testing.assert_array_equal(m.start_blocks[n][:, 4:], b.start_blocks[n])
    # One without its returns' starts (the merge raised a KeyError before): no starts kept.
    half = a.merge(with_starts(_dataset(3, seed=2), returns=False))
    assert not half.has_starts and not half.return_start_blocks
    none = _dataset(3, seed=2)
    none.start_blocks, none.return_start_blocks = {}, {}
    assert not a.merge(none).has_starts


def test_missing_dataset_file_names_it(tmp_path):
    with pytest.raises(DatasetError, match="does not exist"):
        SensorimotorDataset.load(tmp_path / "nope.npz")


def test_only_valid_keeps_the_columns_sensed_at_both_ends():
    d = _dataset(5)
    d.valid = np.array([True, False, True, True, False])
    kept = d.only_valid()
    assert kept.N == 3 and kept.valid.all()
    np.testing.assert_array_equal(kept.S(), d.S()[:, [0, 2, 3]])
    np.testing.assert_array_equal(kept.A, d.A[:, [0, 2, 3]])


@pytest.mark.parametrize(
    "field, value",
    [
        ("schema_version", np.array(2.5)),
        ("schema_version", np.array("two")),
        ("A", np.array(3.0)),
        ("A", np.array(["a", "b"])),
        ("return_block_1", np.zeros((2, 9))),
        ("A_return", np.zeros(4)),
        ("provenance_json", np.array("{not json")),
        ("normalisation_json", np.array('["a list"]')),
        ("modalities", np.array(3)),
        ("valid", np.array([1.0, 2.0])),
        ("duration", np.array("long")),
        ("has_return", np.array([True, False])),
        ("joint_names", np.zeros((2, 2))),
    ],
)
def test_a_malformed_field_is_a_one_line_dataset_error_naming_it(tmp_path, field, value):
    path, arrays = _saved_arrays(tmp_path)
    arrays[field] = value
    np.savez(path, **arrays)
    with pytest.raises(DatasetError) as info:
        SensorimotorDataset.load(path)
    message = str(info.value)
    names = {"return_block_1": "return_blocks['vision']", "normalisation_json": "normalisation"}
    assert field in message or names.get(field, field) in message, message
    assert str(path) in message and "\n" not in message
