"""Draws docs/figures/view_page.webp: a page of `rotchain show` as headless Chromium shows
it, at a time given, with the time slider and the buttons.

    python docs/figures/page_screenshot.py third_mode.html 20.0

It needs Playwright and Debian's chromium (the browser tests' setup).
"""

import io
import pathlib
import shutil
import sys

from PIL import Image
from playwright.sync_api import sync_playwright

HERE = pathlib.Path(__file__).resolve().parent
PLOT = "document.querySelector('.js-plotly-plot')"


def screenshot(page: pathlib.Path, time: float) -> Image.Image:
    """The page at the frame shown at ``time`` (s)."""
    chromium = next(p for p in map(shutil.which, ("chromium", "chromium-browser")) if p)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        tab = browser.new_context(offline=True, viewport={"width": 1200, "height": 780}).new_page()
        tab.goto(page.resolve().as_uri())
        tab.wait_for_function(f"{PLOT} && {PLOT}._fullLayout && {PLOT}._fullLayout.scene")
        steps = tab.evaluate(f"{PLOT}._fullLayout.sliders[0].steps.map(s => parseFloat(s.label))")
        frame = max(k for k, t in enumerate(steps) if t <= time + 1e-9)
        tab.evaluate(f"Plotly.animate({PLOT}, ['{frame}'], {{frame: {{duration: 0, redraw: true}}, transition: {{duration: 0}}, mode: 'immediate'}})")
        tab.evaluate(f"Plotly.relayout({PLOT}, {{'sliders[0].active': {frame}}})")
        tab.wait_for_timeout(800)
        shot = tab.screenshot()
        browser.close()
    return Image.open(io.BytesIO(shot)).convert("RGB")


if __name__ == "__main__":
    screenshot(pathlib.Path(sys.argv[1]), float(sys.argv[2])).save(HERE / "view_page.webp", quality=85)
