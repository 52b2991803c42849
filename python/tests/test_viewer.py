"""viewer.html and `cargo xtask serve` in a real browser: headless Chromium (Debian's
`chromium` and `chromium-driver`) driven through WebDriver (selenium). Screenshots are
saved under target/viewer-screenshots/.

Without selenium or Chromium the tests are skipped, except under CI=true, where they fail.
"""

import os
import shutil
import socket
import subprocess
import time
import urllib.request

import pytest

from conftest import REPO, SCENARIOS, xtask_binary

ARTIFACTS = REPO / "target" / "viewer-screenshots"


def need(condition, why):
    if not condition:
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        need(False, "selenium is not installed (pip install selenium)")
    chromium = shutil.which("chromium")
    driver = shutil.which("chromedriver")
    need(chromium and driver, "no chromium/chromedriver (apt-get install chromium chromium-driver)")
    options = Options()
    options.binary_location = chromium
    profile = tmp_path_factory.mktemp("chromium-profile")
    for flag in [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        f"--user-data-dir={profile}",
        "--window-size=1200,950",
    ]:
        options.add_argument(flag)
    drv = webdriver.Chrome(service=Service(executable_path=driver), options=options)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    yield drv
    drv.quit()


def wait_for(predicate, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


# Counts the canvas pixels that are not the white background.
INKED = """
const c = document.getElementById(arguments[0]);
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
let n = 0;
for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250)) n++;
return n;
"""


def test_viewer_html_of_the_default_reach_draws_and_plays(browser, xtask, tmp_path):
    out = tmp_path / "reach"
    xtask("reach", "--quiet", "--out", str(out))
    page = out / "viewer.html"
    browser.get(page.as_uri())
    assert browser.find_element("id", "title").text.startswith("octoarm reach")
    frames = browser.execute_script("return window.octoarm.state.frames.length")
    assert frames > 100
    assert browser.find_element("id", "frame-count").text == f"frame 1 / {frames}"
    assert browser.execute_script(INKED, "arm") > 2000, "the arm view is blank"
    assert browser.execute_script(INKED, "curves") > 500, "the curves are blank"
    before = browser.execute_script("return window.octoarm.state.drawnTipPx")
    browser.find_element("id", "speed").send_keys("4×")
    browser.find_element("id", "play").click()
    wait_for(lambda: browser.execute_script("return window.octoarm.state.index") >= 20, 10, "20 frames played")
    shown = int(browser.find_element("id", "frame-count").text.split()[1])
    assert shown > 20
    after = browser.execute_script("return window.octoarm.state.drawnTipPx")
    assert abs(after[0] - before[0]) + abs(after[1] - before[1]) > 20, "the drawn tip did not move"
    browser.save_screenshot(str(ARTIFACTS / "viewer-reach.png"))


# How many pixels of the arm canvas's quadrant (0-3: top, side, end, orbit) differ from
# the copy of it kept by the last call for that quadrant (from transparent pixels on the
# first call, so the drawn ones); the copy is renewed.
QUADRANT_CHANGED = """
const c = document.getElementById('arm'), q = arguments[0];
const w = c.width / 2, h = c.height / 2;
const d = c.getContext('2d').getImageData((q % 2) * w, Math.floor(q / 2) * h, w, h).data;
window.__quadrants = window.__quadrants || {};
const before = window.__quadrants[q] || new Uint8ClampedArray(d.length);
let n = 0;
for (let i = 0; i < d.length; i += 4) if (d[i] !== before[i] || d[i + 1] !== before[i + 1] || d[i + 2] !== before[i + 2] || d[i + 3] !== before[i + 3]) n++;
window.__quadrants[q] = d.slice();
return n;
"""


def test_viewer_html_of_the_default_3d_simulation_draws_plays_and_orbits(browser, xtask, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    out = tmp_path / "simulate3d"
    xtask("simulate", "--quiet", "--scenario", str(SCENARIOS / "simulate-3d.toml"), "--out", str(out))
    assert (out / "motion.gif").stat().st_size > 10_000
    browser.get((out / "viewer.html").as_uri())
    assert browser.find_element("id", "title").text.startswith("octoarm 3D simulation")
    frames = browser.execute_script("return window.octoarm.state.frames.length")
    assert frames == 101  # 4 s at 25 frames per simulated second, both ends
    assert browser.find_element("id", "frame-count").text == f"frame 1 / {frames}"
    for quadrant in range(4):
        drawn = browser.execute_script(QUADRANT_CHANGED, quadrant)
        assert drawn > 2000, f"view {quadrant} is blank ({drawn} pixels drawn)"
    assert browser.execute_script(INKED, "curves") > 500, "the curves are blank"
    before = browser.execute_script("return window.octoarm.state.drawnTipPx3")
    browser.find_element("id", "speed").send_keys("4×")
    browser.find_element("id", "play").click()
    wait_for(lambda: browser.execute_script("return window.octoarm.state.index") >= 40, 10, "40 frames played")
    wait_for(lambda: not browser.execute_script("return window.octoarm.state.playing"), 10, "the end")
    assert browser.find_element("id", "frame-count").text == f"frame {frames} / {frames}"
    after = browser.execute_script("return window.octoarm.state.drawnTipPx3")
    moved = [abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in zip(after, before)]
    assert min(moved) > 5 and max(moved) > 20, f"the drawn tip did not move: {moved}"
    browser.save_screenshot(str(ARTIFACTS / "viewer-3d.png"))

    # Dragging in the orbit view turns it, and only it.
    for quadrant in range(4):
        browser.execute_script(QUADRANT_CHANGED, quadrant)
    canvas = browser.find_element("id", "arm")
    (
        ActionChains(browser)
        .move_to_element_with_offset(canvas, 190, 140)
        .click_and_hold()
        .move_by_offset(-90, 10)
        .move_by_offset(-30, 25)
        .release()
        .perform()
    )
    assert browser.execute_script("return window.octoarm.orbit.drags") >= 2
    changed = [browser.execute_script(QUADRANT_CHANGED, quadrant) for quadrant in range(4)]
    assert changed[3] > 1000 and changed[:3] == [0, 0, 0], changed
    browser.save_screenshot(str(ARTIFACTS / "viewer-3d-orbited.png"))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server():
    binary = xtask_binary()
    need(binary.exists(), f"{binary} not found: run `cargo build --release -p xtask` first")
    port = free_port()
    proc = subprocess.Popen(
        [str(binary), "serve", "--port", str(port)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    url = f"http://127.0.0.1:{port}/"

    def up():
        try:
            return urllib.request.urlopen(url, timeout=1).status == 200
        except OSError:
            return proc.poll() is not None

    wait_for(up, 20, "cargo xtask serve to answer")
    assert proc.poll() is None, proc.stderr.read()
    yield url
    proc.terminate()
    proc.wait(timeout=10)


def test_serve_a_clicked_target_is_reached_by_the_drawn_tip_and_the_optimiser_numbers_shown(browser, server):
    from selenium.webdriver.common.action_chains import ActionChains

    browser.get(server)
    wait_for(lambda: browser.execute_script("return !!window.octoarm"), 10, "the page")
    canvas = browser.find_element("id", "arm")
    w, h = canvas.size["width"], canvas.size["height"]

    def click_and_settle(target, plans):
        px = browser.execute_script("return window.octoarm.worldToPx(arguments[0], arguments[1])", *target)
        requests = browser.execute_script("return window.octoarm.state.requests")
        # Offsets from the canvas element's centre (its 1 px border included in its size).
        ActionChains(browser).move_to_element_with_offset(
            canvas, round(px[0] + 1 - w / 2), round(px[1] + 1 - h / 2)
        ).click().perform()
        wait_for(lambda: browser.execute_script("return window.octoarm.state.plans") >= plans, 10, "the plan")
        wait_for(lambda: browser.execute_script("return window.octoarm.state.ended"), 30, "the motion to end")
        # A click asks for one plan (on pointerdown), not a second one on release.
        assert browser.execute_script("return window.octoarm.state.requests") == requests + 1
        tip_px, target_px, aimed, frames = browser.execute_script(
            "const s = window.octoarm.state;"
            "return [s.drawnTipPx, window.octoarm.worldToPx(...s.targets[0]), s.targets[0], s.frames.length]"
        )
        # The click lands within a pixel or two (≈ 0.5 mm each) of the target asked for.
        assert abs(aimed[0] - target[0]) < 2.5e-3 and abs(aimed[1] - target[1]) < 2.5e-3, aimed
        assert frames >= 50
        distance = ((tip_px[0] - target_px[0]) ** 2 + (tip_px[1] - target_px[1]) ** 2) ** 0.5
        assert distance <= 3.0, f"drawn tip {distance:.1f} px from the target"
        optimiser_ms = float(browser.find_element("id", "optimizer-ms").text)
        latency_ms = float(browser.find_element("id", "latency").text)
        cost = float(browser.find_element("id", "cost").text)
        assert 0 < optimiser_ms < 1000 and 0 < latency_ms < 5000 and cost > 0
        parts = browser.execute_script("return window.octoarm.state.latencyParts")
        print(
            f"page: target {target}: optimiser {optimiser_ms:.2f} ms, click to first frame drawn "
            f"{latency_ms:.1f} ms (answer {parts['answer_ms']:.1f} ms, first bytes "
            f"{parts['first_bytes_ms']:.1f} ms, server {parts['server_ms']:.1f} ms), "
            f"drawn tip {distance:.2f} px from the target"
        )
        return latency_ms

    click_and_settle([0.12, 0.14], 1)
    browser.save_screenshot(str(ARTIFACTS / "serve-reach.png"))
    # Re-plans from where the arm is: the page's click to its first frame drawn.
    replans = [click_and_settle(t, k + 2) for k, t in enumerate([[0.16, 0.06], [0.1, 0.12], [0.15, 0.02]])]
    browser.save_screenshot(str(ARTIFACTS / "serve-replan.png"))
    load = os.getloadavg()[0]
    print(f"page: re-plan latency median {sorted(replans)[1]:.1f} ms of {replans} (load {load:.1f})")
