"""The ground control station in a real headless browser (Debian's chromium through its chromedriver):
the page shows the SIL cars moving, the robot's attention and what every node reports of itself, its
E-STOP stops the robot within the e-stop bound (and the robot reports it), and its release lets the fleet
go again; its recording button writes a bag."""

from __future__ import annotations

import math
import os
import shutil
import threading
import time
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.gcs import GcsNode
from sgnav.bridge.recording import read_trajectories
from sgnav.bridge.sil import start_fleet

ROOT = Path(__file__).resolve().parents[2]
CHECKPOINT = ROOT / "experiments" / "checkpoints" / "sg_hdrl_circle5.pt"
# The world zeroes a car's command on the e-stop (the fault table's bound, 0.25 s), then the car slows
# at the acceleration limit (1.5 m/s at 8 m/s^2: 0.19 s) and its next state is at most 0.05 s later.
ESTOP_TO_STANDSTILL = 0.25 + 1.5 / 8.0 + 0.05
CHROMEDRIVER = shutil.which("chromedriver")


def robot(gcs: GcsNode):
    with gcs.lock:
        return gcs.states.get("robot", (None, 0.0))[0]


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = condition()
        if got:
            return got
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.mark.realtime
@pytest.mark.skipif(CHROMEDRIVER is None, reason="needs Debian's chromium and chromium-driver (.ci/run installs them)")
def test_the_page_shows_the_fleet_and_its_estop_stops_the_robot(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By

    overrides = [f"checkpoint={CHECKPOINT}", f"out={tmp_path}", "sil.recorder=false", "env.num_humans=3"]
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", overrides)
        procs, endpoint = start_fleet(cfg, overrides)
        gcs_cfg = compose("bridge", [*overrides, f"zenoh.endpoint={endpoint}", "role=gcs", "gcs.port=0"])
    gcs = GcsNode(gcs_cfg)
    thread = threading.Thread(target=gcs.run)
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1100,760"):
        options.add_argument(arg)
    browser = None
    try:
        thread.start()
        wait_for(lambda: gcs.url, 30, "the station's web server")
        browser = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        browser.get(gcs.url)

        def page_robot():
            return browser.execute_script(
                "return window.sgnav && window.sgnav.cars.robot.x !== undefined ? window.sgnav.cars.robot : null"
            )

        start = wait_for(page_robot, 60, "the robot on the page")
        wait_for(
            lambda: math.dist((start["x"], start["y"]), (page_robot()["x"], page_robot()["y"])) > 0.3,
            30,
            "the robot moving on the page",
        )
        rows = browser.execute_script("return [...document.querySelectorAll('#health tbody tr')].map(r => r.id)")
        assert rows == ["car-robot", "car-car_0", "car-car_1", "car-car_2"]  # redrawn at each snapshot
        # The robot's attention over the three humans, and what every car and the world report of themselves.
        attention = browser.execute_script("return window.sgnav.attention")
        assert sorted(attention) == ["car_0", "car_1", "car_2"]
        assert all(w > 0 for w in attention.values()) and sum(attention.values()) < 1
        wait_for(
            lambda: (
                browser.execute_script("return [...document.querySelectorAll('#reports tbody tr')].map(r => r.id)")
                == ["report-robot", "report-car_0", "report-car_1", "report-car_2", "report-gcs", "report-world"]
            ),
            10,
            "every node's report on the page",
        )
        # Driving, the robot reports ok; on a loaded machine a watchdog may hold it for a moment first (a
        # stale state or command: level warn, the reason as its message), never an error before the e-stop.
        seen = []

        def robot_reports_ok():
            report = browser.execute_script("return window.sgnav.cars.robot.reported.robot")
            seen.append((report["level"], report["message"]))
            return report["level"] == "ok"

        try:
            wait_for(robot_reports_ok, 5, "the robot to report ok")
        except AssertionError as timed_out:
            raise AssertionError(f"{timed_out}; it reported {sorted(set(seen))}") from None
        assert all(level in ("ok", "warn") for level, _ in seen), seen
        assert browser.execute_script("return esc('<img src=x>')") == "&#60;img src=x&#62;"  # reports are text

        record = browser.find_element(By.ID, "record")
        record.click()  # start a recording, then stop it
        wait_for(lambda: browser.find_element(By.ID, "record").text == "Stop recording", 5, "the recording to start")
        time.sleep(0.5)
        browser.find_element(By.ID, "record").click()
        wait_for(lambda: len(browser.execute_script("return window.sgnavResults")) == 2, 5, "the recording to stop")
        bag = tmp_path / "gcs_recording_1"
        assert (bag / "metadata.yaml").is_file() and read_trajectories(bag)["robot"].shape[0] >= 5

        clicked = robot(gcs).stamp
        browser.find_element(By.ID, "estop").click()
        stopped = wait_for(
            lambda: (s := robot(gcs)) and s.stamp > clicked and math.hypot(s.vx, s.vy) < 1e-9 and s,
            10,
            "the robot to stop",
        )
        assert stopped.stamp - clicked <= ESTOP_TO_STANDSTILL, (
            f"standstill {stopped.stamp - clicked:.3f} s after the click"
        )
        wait_for(lambda: browser.find_element(By.ID, "banner").text == "FLEET E-STOP ENGAGED", 5, "the banner")
        report = wait_for(
            lambda: browser.execute_script(
                "const r = window.sgnav.cars.robot.reported.robot; return r.level === 'error' ? r : null"
            ),
            5,
            "the robot to report its e-stop",
        )
        assert report["message"] == "estop" and int(report["values"]["stops.estop"]) >= 1
        # Every status and attention sample decoded: none too large (the world reports no trajectory)
        counters = browser.execute_script("return window.sgnav.counters")
        assert not [k for k in counters if k.startswith(("rejected_status", "rejected_attention"))], counters
        assert browser.execute_script("return window.sgnav.services.world.age") < 1.0
        held_until = stopped.stamp + 1.0
        while (s := robot(gcs)).stamp < held_until:
            assert math.hypot(s.vx, s.vy) < 1e-9, "the robot moved while the e-stop was engaged"
            time.sleep(0.02)
        if os.environ.get("SGNAV_GCS_SCREENSHOT"):
            browser.save_screenshot(os.environ["SGNAV_GCS_SCREENSHOT"])
        browser.find_element(By.ID, "release").click()
        wait_for(lambda: math.hypot(robot(gcs).vx, robot(gcs).vy) > 0.05, 15, "the robot to move after the release")
        wait_for(lambda: browser.find_element(By.ID, "banner").text == "fleet running", 5, "the banner")
        results = browser.execute_script("return window.sgnavResults")
        assert [r["ok"] for r in results] == [True, True, True, True]
    finally:
        if browser is not None:
            browser.quit()
        gcs.stop.set()
        thread.join(15)
        codes = procs.stop_in_order()
    assert not thread.is_alive()
    assert all(code == 0 for code in codes.values()), codes


def test_the_page_gets_the_scenes_walls():
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", ["env=corridor", "env.num_humans=2", "role=gcs"])
    walls = GcsNode(cfg).snapshot()["obstacles"]
    assert walls == [[[-1.5, -6.0], [-1.5, 6.0]], [[1.5, -6.0], [1.5, 6.0]]]
