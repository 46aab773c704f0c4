"""``report.html`` in a real headless Chromium (Debian's ``chromium``, driven by playwright).

The page is written for the default scenario's plan (``report_fixtures``), opened from ``file://``
in an *offline* browser context, and

* raises no console error and no page error, and requests nothing but the file itself (offline);
* has a slider that a user moves — a click on the slider's rail, then a drag of its grip, as real
  mouse events — and each move changes the drawn frame: the stick figure's SVG path, the time
  marker on the pressure curves, the caption (whose time matches the slider's current value) and
  the pixels of the scene;
* renders something: a full-page screenshot with many distinct colours and non-white pixels.

Chromium must be installed (CI: ``apt-get install chromium`` in ``.ci/run``); without it the test
fails with a message saying so. Playwright's own browser download is never used.
"""

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

import report_fixtures
from transfer_planner.report import write_report
from transfer_planner.report.html import DIV_ID

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"

_JS_STATE = """(id) => {
  const gd = document.getElementById(id);
  const node = (name) => {  // plotly tags each trace's SVG group with its uid
    const t = gd._fullData.find(t => t.name === name);
    return t ? gd.querySelector(`.trace${t.uid}`) : null;
  };
  const grip = gd.querySelector('.slider-grip-rect').getBoundingClientRect();
  return {active: gd._fullLayout.sliders[0].active, n: gd._fullLayout.sliders[0].steps.length,
          person: node('person')?.querySelector('path.js-line')?.getAttribute('d') ?? null,
          marker: node('time')?.querySelector('path.js-line')?.getAttribute('d') ?? null,
          caption: node('caption')?.querySelector('text')?.textContent ?? null,
          current: gd.querySelector('.slider-group > text.slider-label').textContent, grip_x: grip.x + grip.width / 2};
}"""


@pytest.fixture(scope="module")
def report_file(tmp_path_factory):
    scenario, problem, robot, human, traj = report_fixtures.build()
    verification = report_fixtures.verification(robot, human, traj)
    path = tmp_path_factory.mktemp("report") / "report.html"
    write_report(path, traj, problem=problem, robot=robot, human_limits=human, verification=verification,
                 chair=scenario.chair, summary={"scenario": "default"})
    return path


def _browser(p):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"chromium is not installed (looked for `chromium` on PATH and {CHROMIUM}); "
                    "install Debian's package: apt-get install -y chromium (.ci/run does)")
    return p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])


def _png(data: bytes) -> np.ndarray:
    from PIL import Image  # a matplotlib dependency

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def _wait_for_new_frame(page, before):
    page.wait_for_function(f"(b) => ({_JS_STATE})('{DIV_ID}').person !== b && ({_JS_STATE})('{DIV_ID}').active !== null",
                           arg=before["person"], timeout=10_000)
    page.wait_for_timeout(100)  # let the slider's own transition settle
    state = page.evaluate(_JS_STATE, DIV_ID)
    missing = [k for k in ("person", "marker", "caption") if state[k] is None]
    assert not missing, f"not drawn after the slider moved: {missing}"
    return state


def _caption_matches_slider(state):
    t_caption = float(state["caption"].split("=")[1].split("s")[0])
    t_slider = float(state["current"].replace("t =", "").replace("s", ""))
    return abs(t_caption - t_slider) <= 0.05 + 1e-9  # caption: 2 decimals, slider label: 1


def test_report_page_in_headless_chromium(report_file):
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is not installed (pip install -e '.[dev]')")
    html = report_file.read_text(encoding="utf-8")
    assert "<script src=" not in html  # plotly.js is inline
    errors, requests = [], []
    with sync_playwright() as p:
        browser = _browser(p)
        try:
            context = browser.new_context(offline=True, viewport={"width": 1400, "height": 1200})
            page = context.new_page()
            page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(report_file.as_uri())
            page.wait_for_selector(f"#{DIV_ID} .slider-rail-touch-rect", timeout=20_000)
            assert "PASSED" in page.inner_text("#verdict")
            start = page.evaluate(_JS_STATE, DIV_ID)
            assert None not in (start["person"], start["marker"], start["caption"]), start
            assert start["active"] == 0 and start["n"] >= 50 and _caption_matches_slider(start)
            scene = page.locator(f'#{DIV_ID} .nsewdrag[data-subplot="xy"]').bounding_box()
            shot0 = _png(page.screenshot(clip=scene))

            # a click on the rail at 60 % of its length
            rail = page.locator(f"#{DIV_ID} .slider-rail-touch-rect").bounding_box()
            page.mouse.click(rail["x"] + 0.6 * rail["width"], rail["y"] + 0.5 * rail["height"])
            clicked = _wait_for_new_frame(page, start)
            n = clicked["n"]
            assert abs(clicked["active"] - 0.6 * (n - 1)) <= 0.05 * n, clicked["active"]
            assert clicked["grip_x"] > start["grip_x"] + 0.4 * rail["width"]  # the visible grip moved
            assert clicked["marker"] != start["marker"]  # the time marker on the curves moved with it
            assert _caption_matches_slider(clicked) and clicked["caption"] != start["caption"]
            shot1 = _png(page.screenshot(clip=scene))
            changed = np.any(np.abs(shot1.astype(int) - shot0.astype(int)) > 30, axis=-1).mean()
            assert changed > 0.002, changed  # the scene's pixels changed (person, robot, arrows)

            # a drag of the grip back to 25 %
            page.mouse.move(clicked["grip_x"], rail["y"] + 0.5 * rail["height"])
            page.mouse.down()
            page.mouse.move(rail["x"] + 0.25 * rail["width"], rail["y"] + 0.5 * rail["height"], steps=8)
            page.mouse.up()
            dragged = _wait_for_new_frame(page, clicked)
            assert abs(dragged["active"] - 0.25 * (n - 1)) <= 0.05 * n, dragged["active"]
            assert dragged["marker"] not in (start["marker"], clicked["marker"]) and _caption_matches_slider(dragged)

            full = _png(page.screenshot(full_page=True))
        finally:
            browser.close()
    assert not errors, errors
    assert all(u.startswith("file://") for u in requests), requests
    # non-blank: a rendered page has many colours and a good share of non-white pixels
    colours = np.unique(full.reshape(-1, 3), axis=0).shape[0]
    non_white = np.any(full < 235, axis=-1).mean()
    assert colours > 200, colours
    assert non_white > 0.05, non_white
