"""The imitation's Meshcat replay opened in a real browser, offline (issue #16, room 4):
headless Chromium (Debian's ``chromium``, which ``.ci/run`` installs) draws piano.html
from a short run with no network, and the test checks that the screenshot is not blank
and that no request left the page. Where there is no chromium the test is skipped."""

import json
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.pipelines.imitation_files import write_imitation
from drake_mmimit.scenario import Scenario

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        CHROMIUM is None, reason="needs Debian's chromium for the browser check: apt-get install chromium"
    ),
]

# WebGL in headless Chromium here: the old headless mode with SwiftShader (the new one drew a
# white page). No network: every host resolves to nothing, and the browser's own services
# (updates, sync, time) are off, so any request the netlog shows came from the page.
FLAGS = [
    "--headless=old",
    "--no-sandbox",
    "--use-gl=swiftshader",
    "--enable-webgl",
    "--ignore-gpu-blocklist",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-default-apps",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--window-size=800,600",
    "--timeout=8000",  # screenshot once loaded, at most 8 s (a virtual time budget hung 1 run in 3)
]


def open_offline(page, tmp_path) -> tuple[np.ndarray, list[str]]:
    """The screenshot (H, W, 3) of ``page`` in headless Chromium, and the URLs of every
    network request the page made (a file page's initiator is an origin or "null"; the
    browser's own service requests have "not an origin")."""
    shot, netlog = tmp_path / "shot.png", tmp_path / "netlog.json"
    subprocess.run(
        [
            CHROMIUM,
            *FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            f"--log-net-log={netlog}",
            f"--screenshot={shot}",
            page.as_uri(),
        ],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        timeout=120,
        check=False,
    )
    log = json.loads(netlog.read_text())
    start_job = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    requests = []
    for e in log["events"]:
        params = e.get("params", {})
        url = params.get("url", "")
        if e["type"] != start_job or not url or url.startswith(("file:", "data:", "blob:")):
            continue
        if params.get("initiator") != "not an origin":
            requests.append(url)
    return cv2.imread(str(shot))[:, :, ::-1], requests


def test_the_netlog_check_sees_a_page_that_reaches_out(tmp_path):
    page = tmp_path / "leaky.html"
    page.write_text('<html><body><img src="http://leak.invalid/x.png"><script>fetch("https://a.invalid/")</script>')
    _, requests = open_offline(page, tmp_path)
    assert any("leak.invalid" in url for url in requests), requests


def test_the_imitation_replay_draws_the_scene_offline_and_makes_no_request(tmp_path):
    # A short run: the model-based baseline (it needs no babbling) follows 2 s of a
    # demonstration near the hand's rest position.
    scenario = Scenario()
    scenario.imitation.controller = "diffik"
    scenario.imitation.modalities = ["proprioception", "vision", "touch"]  # the demonstration has no fingertip
    t = np.arange(11) * 0.2
    vision = np.c_[0.5 + 0.002 * np.arange(11), np.full(11, 0.55)]
    demonstration = Demonstration(times=t, vision=vision, touch=np.zeros(11), notes=["F4"], rate_hz=5.0)
    result = imitate(None, demonstration, scenario, progress=False)
    files = write_imitation(result, tmp_path / "out")["files"]
    image, requests = open_offline(tmp_path / "out" / "piano.html", tmp_path)
    assert files["replay"].endswith("piano.html")
    assert not requests, requests
    # Not blank: a drawn scene (arm, keys, the grey floor) varies far more than a white page.
    grey = image[:, :, :3].astype(float).mean(axis=2)
    assert grey.std() > 20.0, grey.std()
    # The keyboard's black and white keys are in view (dark and bright pixels both).
    assert (grey < 40).mean() > 0.01 and (grey > 200).mean() > 0.01
