"""``report.html`` in a real headless Chromium (Debian's ``chromium``, driven by playwright).

The page is written for the default scenario's plan (``report_fixtures``), opened from ``file://``
in an *offline* browser context, and

* raises no console error and no page error, and requests nothing but the file itself (offline);
* has a slider that a user moves — a click on the slider's rail, then a drag of its grip, as real
  mouse events — and each move changes the drawn frame: the stick figure's SVG path, the time
  marker on the pressure curves, the caption (whose time matches the slider's current value) and
  the pixels of the scene;
* renders something: a full-page screenshot with many distinct colours and non-white pixels;
* has a 3-D view: plotly's gl3d scene with a WebGL context and its six mesh traces (floor, bed,
  mattress, chair, and the moving robot and person), whose data *and* whose drawn WebGL vertex
  buffers change when the slider moves (read before and after), and whose pixels change.

Chromium is Debian's package (``apt-get install -y chromium``), found as ``chromium`` on ``PATH``;
playwright's own browser download is never used. Without it the test is *skipped*, with the reason
printed (``-ra``), so the README's test command passes on a fresh machine; with
``TRANSFER_PLANNER_REQUIRE_BROWSER=1`` (``.ci/run`` sets it, after installing chromium) a missing
browser *fails* the test. ``browser_decision`` makes that choice; the tests below check it, also by
running this test in a subprocess with chromium hidden from ``PATH``.
"""

import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import report_fixtures
from transfer_planner.report import write_report
from transfer_planner.report.html import DIV_ID

REQUIRE_BROWSER = "TRANSFER_PLANNER_REQUIRE_BROWSER"
BROWSER_NAMES = ("chromium", "chromium-browser")
INSTALL_HINT = "install Debian's package: apt-get install -y chromium (.ci/run does)"


def browser_decision(env=os.environ, which=shutil.which) -> tuple[str, str]:
    """``("run", path)`` when a chromium is on ``env["PATH"]``; otherwise ``("fail", reason)`` if
    ``env[REQUIRE_BROWSER]`` is ``1`` and ``("skip", reason)`` if not."""
    path = env.get("PATH", os.defpath)
    for name in BROWSER_NAMES:
        found = which(name, path=path)
        if found:
            return "run", found
    reason = f"chromium is not installed (looked for {' or '.join(BROWSER_NAMES)} on PATH); {INSTALL_HINT}"
    required = env.get(REQUIRE_BROWSER, "").strip()
    if required not in ("", "0", "1"):
        return "fail", f"{REQUIRE_BROWSER}={required!r}: expected 1 (require the browser) or 0 / unset"
    return ("fail", f"{reason}; {REQUIRE_BROWSER}=1 requires it") if required == "1" else ("skip", reason)


@pytest.fixture(scope="module")
def chromium() -> str:
    """Path of the browser; skips or fails (``browser_decision``) before the report is built."""
    action, detail = browser_decision()
    if action == "skip":
        pytest.skip(detail)
    if action == "fail":
        pytest.fail(detail)
    return detail

_JS_STATE = """(id) => {
  const gd = document.getElementById(id);
  const node = (name) => {  // plotly tags each trace's SVG group with its uid
    const t = gd._fullData.find(t => t.name === name);
    return t ? gd.querySelector(`.trace${t.uid}`) : null;
  };
  const grip = gd.querySelector('.slider-grip-rect').getBoundingClientRect();
  const meshes = gd._fullData.filter(t => t.type === 'mesh3d');
  const sc = gd._fullLayout.scene ? gd._fullLayout.scene._scene : null;
  const total = (a) => Array.from(a).reduce((s, v) => s + v, 0);
  const data3d = (name) => { const t = meshes.find(m => m.name === name); return t ? total(t.x) + total(t.y) + total(t.z) : null; };
  const drawn3d = (name) => {  // the vertex buffer plotly handed to WebGL (gl-mesh3d), not the trace's data
    const t = meshes.find(m => m.name === name); const o = t && sc ? sc.traces[t.uid] : null;
    return o && o.mesh && o.mesh.positions ? o.mesh.positions.reduce((s, p) => s + p[0] + p[1] + p[2], 0) : null;
  };
  return {mesh3d: meshes.map(t => t.name), webgl: !!(sc && sc.glplot && sc.glplot.gl instanceof WebGLRenderingContext),
          robot3d: data3d('robot (3-D)'), person3d: data3d('person (3-D)'),
          robot3d_drawn: drawn3d('robot (3-D)'), person3d_drawn: drawn3d('person (3-D)'),active: gd._fullLayout.sliders[0].active, n: gd._fullLayout.sliders[0].steps.length,
          person: node('person')?.querySelector('path.js-line')?.getAttribute('d') ?? null,
          marker: node('time')?.querySelector('path.js-line')?.getAttribute('d') ?? null,
          caption: node('caption')?.querySelector('text')?.textContent ?? null,
          current: gd.querySelector('.slider-group > text.slider-label').textContent, grip_x: grip.x + grip.width / 2};
}"""


@pytest.fixture(scope="module")
def report_file(chromium, tmp_path_factory):
    scenario, problem, robot, human, traj = report_fixtures.build()
    verification = report_fixtures.verification(robot, human, traj)
    path = tmp_path_factory.mktemp("report") / "report.html"
    write_report(path, traj, problem=problem, robot=robot, human_limits=human, verification=verification,
                 chair=scenario.chair, scenario=scenario, summary={"scenario": "default"})
    return path


def _browser(p, executable: str):
    return p.chromium.launch(executable_path=executable, args=["--no-sandbox"])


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


MESHES_3D = ("floor", "bed", "mattress", "chair", "robot (3-D)", "person (3-D)")
"""The 3-D view's traces (``report.html``: the static furniture, then the moving meshes)."""


def _assert_3d_moved(before, after):
    """The moving meshes' data and their WebGL vertex buffers both changed between two slider positions."""
    for name in ("robot3d", "person3d"):
        assert after[name] != before[name], f"the 3-D {name[:-2]}'s trace data did not change"
        assert after[f"{name}_drawn"] != before[f"{name}_drawn"], f"the drawn 3-D {name[:-2]} did not move"


def test_report_page_in_headless_chromium(chromium, report_file):
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is not installed (pip install -e '.[dev]')")
    html = report_file.read_text(encoding="utf-8")
    assert "<script src=" not in html  # plotly.js is inline
    errors, requests = [], []
    with sync_playwright() as p:
        browser = _browser(p, chromium)
        try:
            # tall enough for the whole figure (the 3-D view below the 2-D one): the slider is clicked in view
            context = browser.new_context(offline=True, viewport={"width": 1400, "height": 1900})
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
            # the 3-D view: a WebGL scene with the furniture drawn once and the moving robot and person
            assert start["webgl"], "no WebGL context in the 3-D scene"
            assert sorted(start["mesh3d"]) == sorted(MESHES_3D), start["mesh3d"]
            assert None not in (start["robot3d_drawn"], start["person3d_drawn"]), start
            view3d = page.locator(f"#{DIV_ID} .gl-container #scene").bounding_box()
            shot3d0 = _png(page.screenshot(clip=view3d))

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
            _assert_3d_moved(start, clicked)
            shot3d1 = _png(page.screenshot(clip=view3d))
            changed3d = np.any(np.abs(shot3d1.astype(int) - shot3d0.astype(int)) > 30, axis=-1).mean()
            assert changed3d > 0.002, changed3d  # the 3-D view's pixels changed (robot, person)

            # a drag of the grip back to 25 %
            page.mouse.move(clicked["grip_x"], rail["y"] + 0.5 * rail["height"])
            page.mouse.down()
            page.mouse.move(rail["x"] + 0.25 * rail["width"], rail["y"] + 0.5 * rail["height"], steps=8)
            page.mouse.up()
            dragged = _wait_for_new_frame(page, clicked)
            assert abs(dragged["active"] - 0.25 * (n - 1)) <= 0.05 * n, dragged["active"]
            assert dragged["marker"] not in (start["marker"], clicked["marker"]) and _caption_matches_slider(dragged)
            _assert_3d_moved(clicked, dragged)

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


# --- the skip / fail choice ----------------------------------------------------------------------


def _fake_which(found: dict):
    return lambda name, path=None: found.get(name)


def test_browser_decision_runs_skips_or_fails():
    present = _fake_which({"chromium": "/opt/bin/chromium"})
    absent = _fake_which({})
    assert browser_decision({"PATH": "/opt/bin"}, present) == ("run", "/opt/bin/chromium")
    assert browser_decision({"PATH": "/opt/bin", REQUIRE_BROWSER: "1"}, present) == ("run", "/opt/bin/chromium")
    assert browser_decision({"PATH": "/x"}, _fake_which({"chromium-browser": "/x/chromium-browser"}))[0] == "run"
    for env in ({"PATH": "/x"}, {"PATH": "/x", REQUIRE_BROWSER: "0"}, {"PATH": "/x", REQUIRE_BROWSER: ""}):
        action, reason = browser_decision(env, absent)
        assert action == "skip" and "chromium is not installed" in reason and "apt-get install -y chromium" in reason
    action, reason = browser_decision({"PATH": "/x", REQUIRE_BROWSER: "1"}, absent)
    assert action == "fail" and f"{REQUIRE_BROWSER}=1 requires it" in reason
    action, reason = browser_decision({"PATH": "/x", REQUIRE_BROWSER: "yes"}, absent)
    assert action == "fail" and "expected 1" in reason  # a typo in CI must not turn the requirement into a skip


def test_browser_decision_uses_the_real_lookup(tmp_path):
    """With the real ``shutil.which``: an executable named chromium on PATH is found, an empty PATH finds none."""
    fake = tmp_path / "bin" / "chromium"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    assert browser_decision({"PATH": str(fake.parent)}) == ("run", str(fake))
    assert browser_decision({"PATH": str(tmp_path)})[0] == "skip"


def _run_hidden(tmp_path, require: str | None) -> subprocess.CompletedProcess:
    """This file's browser test in a fresh pytest with chromium hidden: PATH holds only an empty folder."""
    empty = tmp_path / "empty-path"
    empty.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k != REQUIRE_BROWSER} | {"PATH": str(empty)}
    if require is not None:
        env[REQUIRE_BROWSER] = require
    node = f"{Path(__file__).resolve()}::test_report_page_in_headless_chromium"
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", node], env=env,
                          cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, timeout=300)


def test_missing_browser_is_a_printed_skip_unless_required(tmp_path):
    skipped = _run_hidden(tmp_path, None)
    assert skipped.returncode == 0, skipped.stdout + skipped.stderr
    assert "1 skipped" in skipped.stdout and "chromium is not installed" in skipped.stdout, skipped.stdout
    required = _run_hidden(tmp_path, "1")
    assert required.returncode == 1, required.stdout + required.stderr  # pytest: tests failed
    assert "1 error" in required.stdout or "1 failed" in required.stdout, required.stdout
    assert f"{REQUIRE_BROWSER}=1 requires it" in required.stdout, required.stdout
