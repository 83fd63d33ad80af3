"""The offline HTML replay (husls_lib.replay): what it draws, its bad inputs, and the page in a
browser as a person opens it (headless Chromium, no network)."""
import base64
import io
import json
import os
import shutil
import time

import numpy as np
import pytest

from husls_lib import paths as P
from husls_lib import replay as R
from husls_lib import recording as RC
from husls_lib import view as V

SHIPPED = P.ROOT / "data" / "study" / "neutral_balanced.npz"


@pytest.fixture(scope="module")
def baseline_recording(tmp_path_factory):
    """A 2 s headless viewer recording of the shipped baseline policy, and its replay."""
    d = tmp_path_factory.mktemp("replay")
    V.run_command(V.ViewCommand(policy="data/policies/baseline", headless=True, seconds=2.0,
                                out=str(d / "baseline.npz"), html=str(d / "baseline.html")))
    return d / "baseline.npz", d / "baseline.html"


def test_hull_and_support_polygon_shapes():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]], float)
    h = R.hull_2d(sq)
    assert len(h) == 4 and {tuple(p) for p in h} == {(0, 0), (1, 0), (1, 1), (0, 1)}
    assert np.cross(h[1] - h[0], h[2] - h[0]) > 0  # counter-clockwise


def test_replay_of_a_balanced_trial_draws_its_overlays_and_numbers():
    res = RC.load_results(SHIPPED)
    res = {k: (v[:1, :100] if isinstance(v, np.ndarray) and v.ndim >= 2 else v[:1] if isinstance(v, np.ndarray)
               and v.ndim == 1 and len(v) == len(res["meta"]["seeds"]) else v) for k, v in res.items()}
    res["meta"] = dict(res["meta"], seeds=res["meta"]["seeds"][:1])
    page = R.replay_html(res)
    assert "__VISER_EMBED_DATA__" in page and 'id="husls-panel"' in page and "arm targets" in page
    num = R.trial_numbers(res, 0)
    assert num["sl_mass_kg"] == 25.0 and num["balancer"] and abs(num["duration_s"] - 2.0) < 1e-9
    robot = R.recording_robot(res)
    import mujoco
    d = mujoco.MjData(robot.model)
    d.qpos[:] = res["qpos"][0, 50]
    mujoco.mj_kinematics(robot.model, d)
    seg = R.support_segments(robot.model, d, res["contact"][0, 50])
    assert seg.shape == (R.POLYGON_SEGMENTS, 2, 3) and np.ptp(seg[..., :2]) > 0.1  # a foot or two, ~0.2 m long
    ghost = R.ghost_segments(robot.model, d, R.arm_chains(robot.model))
    assert ghost.shape == (16, 2, 3) and np.isfinite(ghost).all()


def test_bad_inputs_get_one_line_errors(baseline_recording, tmp_path):
    npz, _ = baseline_recording
    with pytest.raises(FileNotFoundError, match="does not exist"):
        R.write_replay(tmp_path / "missing.npz", tmp_path / "x.html")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(npz.read_bytes()[:2000])
    with pytest.raises(ValueError, match="unreadable"):
        R.write_replay(cut, tmp_path / "x.html")
    res = RC.load_results(npz)
    other = dict(res, meta=dict(res["meta"], scenario="neutral"))  # an SL model: more joints
    with pytest.raises(ValueError, match="another model"):
        R.replay_html(other)
    renamed = dict(res, meta=dict(res["meta"], actuators=["hip"] * len(res["meta"]["actuators"])))
    with pytest.raises(ValueError, match="another model"):
        R.replay_html(renamed)
    with pytest.raises(ValueError, match="trial 3 is not in"):
        R.replay_html(res, R.ReplayConfig(trial=3))
    with pytest.raises(ValueError, match="shipped folder"):
        R.write_replay(npz, P.ROOT / "data" / "study" / "x.html")
    with pytest.raises(ValueError, match="must name an .html"):
        R.write_replay(npz, tmp_path / "x.png")
    with pytest.raises(ValueError, match="stride"):
        R.ReplayConfig(stride=0).validated()
    with pytest.raises(ValueError, match="--html"):
        V.ViewCommand(recording=str(npz)).validated()
    with pytest.raises(ValueError, match="--policy is required"):
        V.ViewCommand().validated()


def test_view_replays_an_existing_recording_and_a_push_trial(baseline_recording, tmp_path):
    npz, html = baseline_recording
    assert html.is_file() and html.stat().st_size < 10e6
    out = tmp_path / "again.html"
    V.run_command(V.ViewCommand(recording=str(npz), html=str(out)))
    assert out.read_text().count("__VISER_EMBED_DATA__") == 1
    pushed = tmp_path / "push.npz"
    V.run_command(V.ViewCommand(policy="data/policies/baseline", headless=True, seconds=3.4, push=40.0,
                                out=str(pushed), html=str(tmp_path / "push.html")))
    res = RC.load_results(pushed)
    f = res["push_force"][0]
    on = np.flatnonzero(np.abs(f).sum(axis=1) > 0)
    assert res["meta"]["push"]["impulse"] == 40.0 and len(on) == 10  # 0.2 s at 50 Hz, from 3 s on
    assert np.allclose(f[on].sum(axis=0)[1] * 0.02, 40.0)
    assert '"push"' not in (tmp_path / "push.html").read_text()[:100] and "push</span>" in (tmp_path / "push.html").read_text()


# ------------------------------------------------------------------ in a browser, as a person --
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")
needs_browser = pytest.mark.skipif(
    not (CHROMIUM and DRIVER) and not os.environ.get("CI"),
    reason="headless Chromium not installed (apt-get install chromium chromium-driver; .ci/run installs it)")


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
              "--window-size=1000,700", "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>"):
        opts.add_argument(a)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    drv = webdriver.Chrome(service=Service(DRIVER), options=opts)
    drv.set_network_conditions(offline=True, latency=0, download_throughput=0, upload_throughput=0)
    return drv


def _open(drv, page, timeout=60.0):
    """Load ``page`` and wait until the playback bar is drawn and the scene has had time to load."""
    from selenium.webdriver.common.by import By
    drv.get(page.as_uri())
    t0 = time.time()
    while not drv.find_elements(By.CSS_SELECTOR, ".mantine-Slider-root"):
        assert time.time() - t0 < timeout, "the replay's timeline never appeared"
        time.sleep(0.5)
    time.sleep(4.0)


def _pixels(drv) -> np.ndarray:
    import matplotlib.image as mpimg
    png = base64.b64decode(drv.execute_cdp_cmd("Page.captureScreenshot", {"format": "png"})["data"])  # DevTools'
    img = mpimg.imread(io.BytesIO(png), format="png")[..., :3]  # own capture: WebDriver's times out on SwiftShader
    h, w = img.shape[:2]
    return img[int(0.25 * h):int(0.9 * h), int(0.3 * w):int(0.7 * w)]  # the middle: no panel, no bar


@needs_browser
def test_the_replay_opens_offline_in_chromium_draws_the_robot_and_seeks(baseline_recording, tmp_path):
    import viser
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    _, html = baseline_recording
    empty = tmp_path / "empty.html"  # the same client and floor grid, no robot
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        page = server.get_scene_serializer().as_html()
        head = page.index("<head>") + len("<head>")
        empty.write_text(page[:head] + R.FULL_OPACITY + page[head:])
    finally:
        server.stop()
    drv = _browser()
    try:
        _open(drv, empty)
        blank = _pixels(drv)
        _open(drv, html)
        first, t0 = _pixels(drv), time.time()
        # a loaded 2-core machine (CI beside other jobs) can take longer than _open's wait to build the
        # scene: look again until the robot is drawn, for up to 2 minutes; the assertion below is unchanged
        while (np.abs(first - blank).max(axis=-1) > 0.15).mean() <= 0.01 and time.time() - t0 < 120:
            time.sleep(3.0)
            first = _pixels(drv)
        opacity = drv.execute_script("return getComputedStyle(document.querySelector('canvas')).opacity")
        assert opacity == "1", f"the scene's canvas is drawn at opacity {opacity}"
        errors = drv.find_element(By.ID, "husls-replay-errors").get_attribute("textContent")
        assert errors == "", errors
        severe = [e["message"] for e in drv.get_log("browser") if e["level"] == "SEVERE"]
        assert not severe, severe
        urls = [json.loads(e["message"])["message"]["params"].get("request", {}).get("url", "")
                for e in drv.get_log("performance")]
        fetched = [u for u in urls if u and not u.startswith(("file:", "data:", "blob:"))]
        assert not fetched, f"the page fetched {fetched}"
        drawn = np.abs(first - blank).max(axis=-1) > 0.15
        assert drawn.mean() > 0.01, f"the robot is not drawn: {drawn.mean():.4f} of the middle differs from an empty scene"
        for _ in range(3):  # a click on a busy 2-core machine can land while the page is re-rendering
            slider = drv.find_element(By.CSS_SELECTOR, ".mantine-Slider-root")
            ActionChains(drv).move_to_element_with_offset(slider, int(slider.size["width"] * 0.3), 0).click().perform()
            time.sleep(2.0)
            t = float(drv.find_element(By.CSS_SELECTOR, "input.mantine-NumberInput-input").get_attribute("value"))
            if 1.4 <= t <= 1.8:
                break
        assert 1.4 <= t <= 1.8, f"seeking to 80 % of the 2 s timeline shows t = {t} (clicked 3 times)"
        later = _pixels(drv)
        assert (np.abs(later - first).max(axis=-1) > 0.15).mean() > 0.005, "seeking did not change the picture"
    finally:
        drv.quit()
