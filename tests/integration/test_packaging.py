"""What a package user finds at its root (issue #16, room 5): the built wheel carries the
LICENSE, its metadata names the license and classifiers, and it ships every subpackage."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]


def test_the_built_wheel_carries_the_license_its_metadata_and_every_subpackage(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = tmp_path.glob("drake_mmimit-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    licence = [n for n in names if n.endswith("licenses/LICENSE")]
    assert licence, names
    assert "BSD 3-Clause License" in zipfile.ZipFile(wheel).read(licence[0]).decode()
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("METADATA"))).decode()
    assert "License-Expression: BSD-3-Clause" in metadata and "License-File: LICENSE" in metadata
    assert "Classifier: Topic :: Scientific/Engineering" in metadata
    for package in sorted(p for p in (ROOT / "drake_mmimit").iterdir() if (p / "__init__.py").is_file()):
        assert f"drake_mmimit/{package.name}/__init__.py" in names, package.name
    assert "drake_mmimit/models/icub_left_arm.sdf" in names
    assert "drake_mmimit/py.typed" in names  # PEP 561: the package is typed
