"""What the CLI does with bad input and with bugs (issue #7, must-show 5 and 8): the project's
own input errors are one line, raised before any simulation runs; any other exception is
a bug and shows its traceback."""

import pytest

from drake_mmimit import cli
from drake_mmimit.experiments.sweep import check_config
from drake_mmimit.perception.tactile import TactileBinarizer

pytestmark = pytest.mark.slow


def test_a_bug_raising_value_error_inside_a_system_shows_its_traceback(tmp_path, monkeypatch):
    def broken_update(self, context, discrete_state):
        raise ValueError("a bug deep inside the binarizer")

    monkeypatch.setattr(TactileBinarizer, "_update", broken_update)
    with pytest.raises(ValueError, match="a bug deep inside the binarizer") as info:
        cli.main(["scene", "--seconds", "0.1", "--out", str(tmp_path / "out")])
    # It reached main's caller as itself (Python prints its traceback), not as one line.
    assert info.traceback[-1].name == "broken_update"


@pytest.mark.parametrize("command", [["scene"], ["explore", "--primitives", "2"]])
def test_an_out_path_that_is_an_existing_file_is_refused_before_any_simulation(
    tmp_path, capsys, no_simulation, command
):
    taken = tmp_path / "taken"
    taken.write_text("a file, not a folder")
    assert cli.main([*command, "--out", str(taken)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(taken) in err and "existing file" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    "yaml_text, field",
    [
        ("exploration: {duration: fast}\n", "exploration.duration"),
        ("exploration: {vmin_deg_s: 5}\n", "exploration.vmin_deg_s"),
        ("noise: {taxel_blink_probability: 7}\n", "noise.taxel_blink_probability"),
        ("arm: [1, 2\n", "malformed YAML"),
    ],
)
def test_a_bad_scenario_file_is_one_line_naming_the_field_before_any_simulation(
    tmp_path, capsys, no_simulation, yaml_text, field
):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml_text)
    assert cli.main(["explore", "--primitives", "2", "--out", str(tmp_path / "o"), "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1


def test_a_missing_scenario_file_is_one_line_naming_it(tmp_path, capsys, no_simulation):
    missing = tmp_path / "nope.yaml"
    assert cli.main(["scene", "--out", str(tmp_path / "o"), "--scenario", str(missing)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(missing) in err and len(err.splitlines()) == 1


def test_help_shows_defaults_and_descriptions_without_rest_markup(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    top = capsys.readouterr().out
    assert "``" not in top and "scene" in top and "explore" in top
    with pytest.raises(SystemExit):
        cli.main(["scene", "--help"])
    scene = capsys.readouterr().out
    assert "(default: 2.0)" in scene and "eye_tracked.png" in scene
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.startswith("drake-mmimit ")


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["experiment", "success", "--repetitions", "0"], "--repetitions: expected a whole number >= 1, got '0'"),
        (["experiment", "table2"], "invalid choice: 'table2'"),
    ],
)
def test_bad_experiment_arguments_are_one_line_naming_the_argument(tmp_path, capsys, no_simulation, argv, expected):
    with pytest.raises(SystemExit) as info:
        cli.main([*argv, "--out", str(tmp_path / "o")])
    assert info.value.code == 2
    assert expected in capsys.readouterr().err.strip().splitlines()[-1]


def test_an_experiment_folder_holding_another_configuration_is_refused_before_any_simulation(
    tmp_path, capsys, no_simulation
):
    check_config(tmp_path, "table1", {"variant": "paper"})
    assert cli.main(["experiment", "success", "--repetitions", "2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds results of another configuration" in err and len(err.splitlines()) == 1


def test_a_dask_scheduler_that_does_not_answer_is_one_line_before_any_simulation(tmp_path, capsys, no_simulation):
    argv = ["experiment", "success", "--dask", "tcp://127.0.0.1:9", "--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "no Dask scheduler answers at 'tcp://127.0.0.1:9'" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    "melody, expected",
    [
        ("", "--melody: the melody is empty"),
        ("E4 C6", "--melody: note 'C6' is outside the keyboard's octave"),
        ("E4 Do4", "--melody: 'Do4' is not a note name"),
    ],
)
@pytest.mark.parametrize("command", ["piano", "demonstrate"])
def test_a_bad_melody_is_one_line_naming_the_note_before_any_simulation(
    tmp_path, capsys, no_simulation, command, melody, expected
):
    out = tmp_path / "out"
    assert cli.main([command, "--melody", melody, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "\n" not in err and not out.exists()
