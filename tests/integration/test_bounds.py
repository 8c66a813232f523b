"""Every magnitude bounded where it enters (issue #27, item 5): a value that would take hours
or more memory than the machine has is one line naming the field and the bound, before
anything is allocated or simulated, and leaves nothing behind."""

import pytest

from drake_mmimit.cli import main
from drake_mmimit.errors import ConfigError
from drake_mmimit.experiments.repetitions import check_repetitions
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.scenario import Scenario

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(
    "argv, message",
    [
        (["scene", "--seconds", "1e9"], "argument --seconds: expected at most 1800 s"),
        (["explore", "--primitives", "10000000"], "argument --primitives: expected at most 5000 primitives"),
        (["explore", "--primitives", "5", "--duration", "1e6"], "argument --duration: expected at most 60 s"),
        (["piano", "--primitives", "1e9"], "argument --primitives: expected a whole number"),
        (["piano", "--workers", "100000"], "argument --workers: expected at most 256 processes"),
        (["experiment", "success", "--repetitions", "1000000"], "argument --repetitions: expected at most 1000"),
        (["experiment", "inference", "--hold", "1e9"], "argument --hold: expected at most 1800 s"),
    ],
)
def test_a_count_or_a_duration_that_would_take_hours_is_refused_by_the_cli_in_one_line(
    tmp_path, capsys, no_simulation, argv, message
):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as e:
        main([*argv, "--out", str(out)])
    assert e.value.code == 2
    assert message in capsys.readouterr().err.strip().splitlines()[-1]
    assert not out.exists()


def test_the_python_entry_points_refuse_the_same_bounds_before_they_allocate(no_simulation):
    with pytest.raises(ConfigError, match="n_primitives: expected at most 5000 primitives"):
        run_exploration(Scenario(), 10**9)  # would sample 10^9 primitives before babbling
    with pytest.raises(ConfigError, match="repetitions: expected at most 1000 repetitions"):
        check_repetitions(10**6)
