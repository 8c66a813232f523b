"""Outputs are written atomically, with the usual file mode, into a folder checked first."""

import os
import stat

import pytest

from drake_mmimit.errors import OutputPathError
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic, write_text_atomic


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_outputs_are_readable_by_group_and_others_under_the_default_umask(tmp_path, umask_022):
    for path in (
        write_text_atomic(tmp_path / "a.html", "<html></html>"),
        write_bytes_atomic(tmp_path / "b.png", b"\x89PNG"),
        write_json_atomic(tmp_path / "c.json", {"x": 1}),
    ):
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path


def test_outputs_follow_a_stricter_umask_too(tmp_path):
    old = os.umask(0o077)
    try:
        path = write_text_atomic(tmp_path / "private.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_an_output_path_that_is_an_existing_file_is_refused_with_one_line(tmp_path):
    existing = tmp_path / "taken"
    existing.write_text("not a folder")
    with pytest.raises(OutputPathError, match="is an existing file") as info:
        ensure_output_dir(existing)
    assert "\n" not in str(info.value)
    with pytest.raises(OutputPathError, match="cannot create"):
        ensure_output_dir(existing / "inside")
    assert ensure_output_dir(tmp_path / "new" / "deeper").is_dir()
