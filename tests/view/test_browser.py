"""The page in a real browser: headless Chromium (Debian's package) driven by Playwright,
offline, finds the scene's objects, moves the slider, plays, and its pixels change
between two times. Skipped where Playwright or Chromium is not installed."""

import shutil

import numpy as np
import pytest

import rotchain
from rotchain.view import scene, write_atlas_html
from rotchain.view.page import NAMES, write_html

sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (apt-get install chromium)")

PLOT = "document.querySelector('.js-plotly-plot')"


@pytest.fixture(scope="module")
def page(tmp_path_factory, held_run, plan):
    folder = tmp_path_factory.mktemp("page")
    model = rotchain.LumpedModel(rotchain.Chain(), links=10)
    atlas = rotchain.sweep(model, np.linspace(1, 40, 8), np.linspace(0.5, 21, 6), np.linspace(0.01, 0.99, 6), progress=False)
    paths = {"held": write_html(scene(held_run), folder / "held.html"), "atlas": write_atlas_html(atlas, folder / "atlas.html", plan)}
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        context = browser.new_context(offline=True, viewport={"width": 1100, "height": 800})
        tab = context.new_page()

        def open_page(k, view=None):
            if view is not None:
                paths[k] = write_html(view, folder / f"{k}.html")
            tab.goto(f"file://{paths[k]}")
            tab.wait_for_function(f"{PLOT} && {PLOT}._fullLayout && {PLOT}._fullLayout.scene")
            tab.wait_for_timeout(300)
            return tab

        yield open_page
        browser.close()


def _state(tab):
    return tab.evaluate(f"[{PLOT}._fullLayout.sliders[0].active, {PLOT}._fullLayout.title.text]")


def test_the_scene_has_its_objects(page):
    names = page("held").evaluate(f"{PLOT}.data.map(d => d.name)")
    assert {NAMES["axis"], NAMES["fixed_end"], "chain", NAMES["markers"], NAMES["circle"]} <= set(names)


def test_the_scene_has_the_arm(page, plan, joints):
    assert NAMES["arm"] in page("arm", scene(plan, joints=joints)).evaluate(f"{PLOT}.data.map(d => d.name)")


def test_the_slider_moves_the_chain_and_the_pixels_change(page):
    tab = page("held")
    before, caption = _state(tab)
    first = tab.screenshot()
    rail = tab.locator(".slider-rail-rect").bounding_box()
    tab.mouse.click(rail["x"] + 0.8 * rail["width"], rail["y"] + rail["height"] / 2)
    tab.wait_for_timeout(500)
    after, later = _state(tab)
    assert after > before and later != caption and later.startswith("t = ")
    from io import BytesIO

    from PIL import Image

    a, b = (np.asarray(Image.open(BytesIO(x)).convert("RGB"), dtype=int) for x in (first, tab.screenshot()))
    assert (np.abs(a - b).sum(axis=-1) > 30).mean() > 1e-3


def test_play_runs_at_real_speed_and_pause_stops_it(page):
    tab = page("held")
    tab.evaluate(f"window.clicks = []; {PLOT}.on('plotly_buttonclicked', e => window.clicks.push(performance.now()))")
    tab.get_by_text("Play", exact=True).click()
    tab.wait_for_timeout(1000)
    tab.get_by_text("Pause", exact=True).click()
    tab.wait_for_timeout(400)
    played, caption = _state(tab)
    pressed = tab.evaluate("window.clicks")
    elapsed = (pressed[1] - pressed[0]) / 1e3
    t = float(caption.split(" s ")[0].removeprefix("t = "))
    # The frame shown is the one of the wall-clock time played, a frame's drawing behind
    # at most (software rendering takes up to 0.2 s a frame); the slider moved with it.
    assert elapsed - 0.5 <= t <= elapsed + 0.05 and played > 0
    tab.wait_for_timeout(500)
    assert _state(tab) == [played, caption]


def test_the_atlas_page_has_its_regions_and_its_slider_moves_the_slice(page):
    tab = page("atlas")
    names = tab.evaluate(f"{PLOT}.data.map(d => d.name)")
    assert "plan" in names and "lambda_max slice" in names and any(n.startswith("stable, open loop: ") for n in names)
    first = tab.evaluate(f"{PLOT}._fullData.find(d => d.type === 'surface').x[0][0]")
    rail = tab.locator(".slider-rail-rect").bounding_box()
    tab.mouse.click(rail["x"] + 0.9 * rail["width"], rail["y"] + rail["height"] / 2)
    tab.wait_for_timeout(500)
    assert tab.evaluate(f"{PLOT}._fullData.find(d => d.type === 'surface').x[0][0]") > first
