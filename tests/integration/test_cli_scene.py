"""``drake-mmimit scene`` writes the eye image and a self-contained replay (issue #2, item 7)."""

import json
import re

import cv2
import numpy as np
import pytest

from drake_mmimit.cli import main
from drake_mmimit.geometry import X_WEye, intrinsics, keyboard_centre
from drake_mmimit.kinematics import project
from drake_mmimit.scenario import Scenario

pytestmark = pytest.mark.slow


def test_scene_writes_png_showing_arm_and_keyboard_and_offline_html(tmp_path, capsys):
    assert main(["scene", "--seconds", "1.0", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "eye.png" in printed and "scene.html" in printed
    image = cv2.imread(str(tmp_path / "eye.png"))[:, :, ::-1]
    scenario = Scenario()
    assert image.shape == (scenario.eye.camera.height, scenario.eye.camera.width, 3)
    sky = np.array(scenario.eye.camera.background.rgba[:3]) * 255
    not_sky = np.abs(image.astype(float) - sky).sum(axis=2) > 40
    # The keyboard's centre and the sleeve at the image's lower left are not sky.
    u, v = project(X_WEye(scenario), keyboard_centre(scenario), *intrinsics(scenario)).astype(int)
    assert not_sky[v - 3 : v + 4, u - 3 : u + 4].all()
    assert not_sky[200:, :60].mean() > 0.5
    # Black keys and a skin-coloured hand are visible.
    assert (image.sum(axis=2) < 60).sum() > 100
    hand = (image[:, :, 0] > 150) & (image[:, :, 0] > image[:, :, 2] + 40)
    assert hand.sum() > 200
    html = (tmp_path / "scene.html").read_text()
    assert len(html) > 100_000 and "set_animation" in html
    assert not re.search(r"<script[^>]+src=[\"']https?:", html)
    assert not re.search(r"<link[^>]+href=[\"']https?:", html)
    summary = json.loads((tmp_path / "scene.json").read_text())
    assert summary["simulated_seconds"] == 1.0


def test_scene_rejects_bad_seconds_with_one_line(tmp_path, capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["scene", "--seconds", "-1", "--out", str(tmp_path)])
    assert "expected a number > 0" in capsys.readouterr().err


def test_scene_rejects_a_bad_scenario_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("arm: {locked_joints: [knee]}\n")
    assert main(["scene", "--out", str(tmp_path), "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "arm.locked_joints" in err and len(err.splitlines()) == 1
