"""The live map in a real browser: a headless Chromium (SwiftShader WebGL), ``gcs demo --web``, a real sitl.

The demo flies one balcony of the reference city at 12x (about 30 s of flight in wall
time) while the tests look at the page; then ``gcs replay --web`` plays its log. Each
test keeps a screenshot (the folder is printed at the end of the session). Skipped,
saying why, only when the front end cannot be installed from the npm registry.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from gcs.web.headless import HeadlessBrowser, install_web

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]  # the first may install the browser (npm ci)
PY = sys.executable
CANVAS_W = 940
"""The 3-D view's width in a 1280 px window (the side panel takes the rest)."""
BACKGROUND = np.array([0x1b, 0x1f, 0x24]) / 255.0


@pytest.fixture(scope="module")
def shots(tmp_path_factory, request):
    d = tmp_path_factory.mktemp("web-screenshots")
    yield d
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    if tr is not None:
        tr.write_line(f"browser test screenshots: {d}")


@pytest.fixture(scope="module")
def browser():
    why = install_web(timeout_s=180.0)  # `make test` ran npm ci already; this is for a bare pytest
    if why is not None:
        pytest.skip(f"headless browser not available: {why}")
    with HeadlessBrowser() as b:
        yield b


class _Served:
    """A ``gcs ... --web`` subprocess: its page's URL, its output so far."""

    def __init__(self, argv: list[str], cwd: Path | None = None):
        self.proc = subprocess.Popen([PY, "-m", "gcs.cli", *argv], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, cwd=cwd)
        self.err: list[str] = []
        self.out = ""
        self.url = None
        end = time.monotonic() + 60
        while self.url is None and time.monotonic() < end:
            line = self.proc.stderr.readline()
            if not line:
                break
            self.err.append(line)
            m = re.search(r"web page: (http://\S+)", line)
            if m:
                self.url = m.group(1)
        threading.Thread(target=self._drain, daemon=True).start()
        assert self.url, "no URL printed: " + "".join(self.err)[-2000:]

    def _drain(self):
        for line in self.proc.stderr:
            self.err.append(line)

    def finish(self, timeout_s: float) -> int:
        self.out, _ = self.proc.communicate(timeout=timeout_s)
        return self.proc.returncode

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture(scope="module")
def demo(tmp_path_factory, browser):
    out = tmp_path_factory.mktemp("web-demo")
    d = _Served(["demo", "--web", "127.0.0.1:0", "--targets", "1", "--speedup", "12", "--out", str(out),
                 "--json"])
    d.out_dir = out
    yield d
    d.stop()


def _canvas(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    return mpimg.imread(path)[:, :CANVAS_W, :3]


def _vehicle(browser, tab=0):
    return browser.eval("window.__gcs.vehicles[1] || null", tab=tab)


def test_the_city_is_drawn_and_differs_without_it(browser, demo, shots):
    browser.open(demo.url, tab=0)
    assert browser.wait("window.__gcs.firstCityFrameMs", 20)
    assert browser.eval("window.__gcs.sceneName") == "manhattan"
    with_city = browser.screenshot(shots / "live_city.png", tab=0)
    browser.open(demo.url + "?nocity", tab=1)
    assert browser.wait("window.__gcs.firstCityFrameMs", 20, tab=1)
    without = browser.screenshot(shots / "live_no_city.png", tab=1)
    browser.close_tab(1)
    a, b = _canvas(with_city), _canvas(without)
    drawn = np.abs(a - BACKGROUND).sum(axis=2) > 0.05
    assert drawn.mean() > 0.3, f"only {drawn.mean():.0%} of the canvas is drawn"
    differs = np.abs(a - b).sum(axis=2) > 0.1
    assert differs.mean() > 0.15, f"the city changes only {differs.mean():.0%} of the canvas"
    assert browser.eval("window.__gcs.cityTriangles") >= 12 * 60  # the reference city's boxes


def test_the_vehicle_marker_moves_as_telemetry_comes(browser, demo, shots):
    first = browser.wait("(v => v && v.armed ? v : null)(window.__gcs.vehicles[1])", 40)
    x, y, z = first["position"]
    later = browser.wait(f"(v => v && Math.hypot(v.position[0] - {x}, v.position[1] - {y}, "
                         f"v.position[2] - {z}) > 20 ? v : null)(window.__gcs.vehicles[1])", 20)
    assert later["t_s"] > first["t_s"]
    assert browser.eval("window.__gcs.statesReceived") > 10
    browser.screenshot(shots / "live_flying.png")


def test_a_reload_mid_flight_resumes_the_live_view(browser, demo, shots):
    before = _vehicle(browser)
    assert before is not None and before["armed"]
    browser.reload()
    again = browser.wait("(v => window.__gcs.connected && v ? v : null)(window.__gcs.vehicles[1])", 15)
    assert again["t_s"] >= before["t_s"]
    assert browser.eval("window.__gcs.trailPoints[1]") > 5  # the trail so far came with the snapshot
    t = again["t_s"]
    assert browser.wait(f"(v => v && v.t_s > {t} + 1)(window.__gcs.vehicles[1])", 10)
    browser.screenshot(shots / "live_after_reload.png")


def test_a_released_parcel_turns_its_balcony_to_delivered(browser, demo, shots):
    assert browser.eval("window.__gcs.balconies.G1") in ("pending", "delivered")
    assert browser.wait("window.__gcs.balconies.G1 === 'delivered'", 40)
    events = browser.eval("[...document.querySelectorAll('#events li')].map(li => li.textContent)")
    assert any("parcel released at G1, delivered" in e for e in events), events
    browser.screenshot(shots / "live_delivered.png")


def test_the_flight_ends_well_with_the_page_open(browser, demo):
    code = demo.finish(120)
    assert code == 0, "".join(demo.err)[-2000:]
    assert '"parcels_delivered": 1' in demo.out


def test_replay_slider_moves_the_vehicle(browser, demo, shots):
    tlog = demo.out_dir / "flight.tlog"
    assert tlog.is_file()
    r = _Served(["replay", str(tlog), "--web", "127.0.0.1:0"])
    try:
        browser.open(r.url, tab=2)
        assert browser.wait("window.__gcs.mode === 'replay' && window.__gcs.firstCityFrameMs", 20, tab=2)
        lo, hi = browser.eval("window.__gcs.replayRange", tab=2)
        positions = []
        for frac in (0.2, 0.3, 0.6):
            browser.eval(f"(s => {{ s.value = '{int(frac * 1000)}'; s.dispatchEvent(new Event('input')); }})"
                         "(document.getElementById('slider'))", tab=2)
            t = browser.eval("window.__gcs.replayT", tab=2)
            assert math.isclose(t, lo + frac * (hi - lo), rel_tol=0.01)
            positions.append(browser.eval("window.__gcs.vehicles[1].position", tab=2))
        assert math.dist(positions[0], positions[1]) > 10
        assert math.dist(positions[1], positions[2]) > 10
        # past the release, the balcony shows delivered; back before it, pending again
        assert browser.eval("window.__gcs.balconies.G1", tab=2) == "delivered"
        browser.screenshot(shots / "replay.png", tab=2)
        browser.eval("(s => { s.value = '0'; s.dispatchEvent(new Event('input')); })"
                     "(document.getElementById('slider'))", tab=2)
        assert browser.eval("window.__gcs.balconies.G1", tab=2) == "pending"
        # play moves time on
        browser.eval("document.getElementById('play').click()", tab=2)
        assert browser.wait(f"window.__gcs.replayT > {lo} + 2", 10, tab=2)
    finally:
        r.stop()
