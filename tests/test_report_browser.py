"""The HTML report in a real browser: Debian's Chromium, headless, driven by Playwright, opens the page from a
file:// URL with every network request refused, and shows the figures and the animated 3D view.

Skipped, with the reason, only where Chromium is not installed (``apt-get install chromium``; .ci/run installs it).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Debian's Chromium is not installed (apt-get install -y "
                                "chromium): the report is not checked in a browser here")

# The flags a closed machine needs (no background networking, no first-run, no component updates); the GPU is
# off, so WebGL runs on Chromium's software renderer.
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
BACKGROUND = (0xF6, 0xF8, 0xFA)  # the viewer's background colour (templates/report.html.j2)
FRAMES_S = (0.0, 0.6)  # s into the motion: the start posture and one mid-lift
LOAD_TIMEOUT_MS = 120_000  # software WebGL and a 1 MB script on a shared core: about 12 s seen here


def _pixels(png: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


@pytest.fixture(scope="module")
def shown(solved_lift, tmp_path_factory):
    """The report opened in Chromium: the page's console messages, refused requests, images and screenshots."""
    from playwright.sync_api import sync_playwright

    from motionspec.api.result import load_result

    from test_report import write_measured

    folder = tmp_path_factory.mktemp("report_browser")
    measured = write_measured(solved_lift, folder / "trial.csv")  # the comparison section is shown too
    path = load_result(solved_lift).report(folder / "report.html", measured=measured)
    seen = {"console": [], "refused": []}
    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(folder / "profile"), executable_path=CHROMIUM, headless=True, args=FLAGS,
            viewport={"width": 1280, "height": 900})
        try:
            def route(r):
                if r.request.url.startswith(("file:", "data:", "blob:")):
                    return r.continue_()
                seen["refused"].append(r.request.url)
                return r.abort()

            context.route("**/*", route)
            page = context.new_page()
            page.on("console", lambda m: seen["console"].append((m.type, m.text)))
            page.on("pageerror", lambda e: seen["console"].append(("pageerror", str(e))))
            page.goto(path.as_uri())
            page.wait_for_function("document.body.dataset.viewer !== undefined", timeout=LOAD_TIMEOUT_MS)
            seen["viewer"] = page.evaluate("document.body.dataset.viewer")
            seen["images"] = page.evaluate("""[...document.querySelectorAll('img.figure')].map(i => ({
                alt: i.alt, complete: i.complete, width: i.naturalWidth, shown: i.getBoundingClientRect().height}))""")
            seen["measured"] = page.evaluate("""(i => i && ({alt: i.alt, complete: i.complete, width: i.naturalWidth,
                shown: i.getBoundingClientRect().height}))(document.getElementById('measured-figure'))""")
            seen["measured_rows"] = page.evaluate(
                "[...document.querySelectorAll('#measured-table tbody tr')].map(r => r.innerText)")
            viewer = page.locator("#motion-viewer")
            viewer.scroll_into_view_if_needed()  # model-viewer plays only while it is on screen
            clock = "document.getElementById('motion-viewer').currentTime"
            start = page.evaluate(clock)
            page.wait_for_timeout(500)
            seen["played"] = (start, page.evaluate(clock))
            seen["frames"] = []
            for t in FRAMES_S:  # the animation paused at given times: the same scene each run
                page.evaluate(f"(v => {{ v.pause(); v.currentTime = {t}; }})(document.getElementById('motion-viewer'))")
                page.wait_for_timeout(300)
                seen["frames"].append(viewer.screenshot())
            page.screenshot(path=str(folder / "report.png"), full_page=True)
            seen["screenshot"] = folder / "report.png"
        finally:
            context.close()
    return seen


def test_the_page_raises_no_console_errors_and_asks_no_network(shown):
    errors = [m for m in shown["console"] if m[0] in ("error", "pageerror")]
    assert not errors, f"console errors: {errors}"
    assert not shown["refused"], f"the page asked for the network: {shown['refused']}"
    assert shown["viewer"] == "loaded", f"the 3D view did not load ({shown['viewer']})"


def test_the_figures_render(shown):
    from motionspec.results.figures import NAMES

    images = shown["images"]
    assert [i["alt"] for i in images] == list(NAMES)
    for image in images:
        assert image["complete"] and image["width"] > 300 and image["shown"] > 200, image
    assert shown["screenshot"].stat().st_size > 50_000


def test_the_comparison_with_measured_data_renders(shown):
    figure = shown["measured"]
    assert figure is not None, "no figure of the comparison with measured data"
    assert figure["complete"] and figure["width"] > 300 and figure["shown"] > 200, figure
    rows = [r.split("\t")[0] for r in shown["measured_rows"]]
    assert rows == ["knee_r", "hip_r", "trunk_pitch", "overall"], shown["measured_rows"]


def test_the_3d_view_draws_the_motion_and_plays_it(shown):
    first, second = (_pixels(frame) for frame in shown["frames"])
    drawn = np.abs(first - np.array(BACKGROUND)).sum(axis=2) > 30  # pixels that are not the empty background
    assert drawn.mean() > 0.02, f"the 3D view is (nearly) blank: {drawn.mean():.1%} of its pixels drawn"
    colours = len(np.unique(first.reshape(-1, 3), axis=0))
    assert colours > 100, f"the 3D view has only {colours} colours: a flat fill, not a shaded scene"
    moved = (np.abs(first - second).sum(axis=2) > 30).mean()
    assert moved > 0.005, f"the scene at {FRAMES_S[1]} s is the scene at {FRAMES_S[0]} s: the animation moves nothing"
    start, later = shown["played"]
    assert later != start, f"the animation does not play on its own (current time stays {start} s)"
