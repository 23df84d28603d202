"""The viewer and the storyboard in a real browser (headless Chromium), and the whole report.

Chromium loads the pages from disk with the network emulated offline and every host name
unresolvable; the tests step through the plans and look at the screenshots' pixels. Skipped,
saying why, only where no Chromium is installed (``.ci/run`` installs Debian's).
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from asgen.planning import PlanOptions, plan
from asgen.report.adapt import report_inputs, scene_of, shown_front
from asgen.report.browser import find_chromium, open_browser
from asgen.report.build import report_files
from asgen.report.scene import COLORS, ShownPlan
from asgen.report.storyboard import contact_sheet, pixels, render_storyboard
from asgen.report.viewer import viewer_html
from helpers import DOWN, tower

CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium found (chromium, chromium-browser, google-chrome or $ASGEN_CHROMIUM); "
    "on Debian: apt-get install chromium (.ci/run does)",
)
MOVING = np.array(COLORS["moving"]) * 255


@pytest.fixture(scope="module")
def wrs(belt_drive_model, belt_drive):
    assembly, relations = belt_drive_model, belt_drive
    front = plan(relations, PlanOptions(runs=2, generations=30))
    return assembly, relations, front


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no Chromium")
    with open_browser(CHROMIUM) as started:
        yield started


def moving_pixels(image: np.ndarray) -> int:
    """Pixels of the moving part's orange: shaded, or pale where seen through parts.

    Orange is red above green above blue with red well above blue; the grey parts (equal
    channels), the blue arrow and the white background are not.
    """
    r, g, b = (image[..., k].astype(int) for k in range(3))
    assert MOVING[0] > MOVING[1] > MOVING[2]  # the colour these tests look for is orange
    return int(((r > g + 15) & (g > b + 15) & (r - b > 60)).sum())


def not_blank(image: np.ndarray) -> bool:
    """Some pixels differ from the background (white), in more than one shade."""
    drawn = (image < 235).any(axis=2)
    return bool(drawn.mean() > 0.003 and len(np.unique(image[drawn], axis=0)) > 20)


@needs_chromium
def test_the_browser_client_reports_console_errors_and_network_requests(browser, tmp_path):
    # the checks the viewer tests rely on can fail: a page that errs and fetches is caught
    page_path = tmp_path / "bad.html"
    page_path.write_text(
        "<script>console.error('broken'); fetch('http://example.org/x').catch(() => {});"
        "null.x;</script>"
    )
    page = browser.page(400, 300)
    page.open(page_path.as_uri())
    page.wait_for("document.readyState === 'complete'")
    problems = page.problems()
    assert any("console.error: broken" in p for p in problems)
    assert any("exception" in p for p in problems)
    assert any("network request: http://example.org/x" in p for p in problems)


@needs_chromium
def test_viewer_steps_through_the_plan_offline(wrs, browser, tmp_path):
    assembly, relations, front = wrs
    scene = scene_of(assembly, relations)
    plans, best = shown_front(relations, front)
    path = tmp_path / "viewer.html"
    path.write_text(viewer_html(scene, plans, best, "WRS"), encoding="utf-8")
    assert path.stat().st_size < 10e6
    page = browser.page(1000, 700)
    page.open(path.as_uri())
    assert page.wait_for("window.asgenViewer && window.asgenViewer.ready") is True
    canvas = page.evaluate(
        "(() => { const r = document.getElementById('view').getBoundingClientRect();"
        " return {x: r.x, y: r.y, width: r.width, height: r.height}; })()"
    )
    shots = []
    for step in (0, 1, 2, 8, scene.n):
        page.evaluate(f"location.hash = '#plan={best}&step={step}'")
        page.wait_for(f"document.body.dataset.state === '{best},{step},1'")
        image = pixels(page.screenshot(canvas))
        assert not_blank(image), f"step {step}: the canvas is blank"
        if step:
            assert moving_pixels(image) > 30, f"step {step}: the moving part is not shown"
        shots.append(image)
        caption = page.evaluate("document.getElementById('caption').textContent")
        part = plans[best].order[step - 1] if step else None
        assert (scene.names[part] in caption) if step else ("assembled model" in caption)
    for before, after in pairwise(shots):
        assert np.abs(before.astype(int) - after.astype(int)).max(axis=2).mean() > 0.5
    # the info table tells the step's check and CSTD
    table = page.evaluate("document.getElementById('info').textContent")
    last = plans[best].n - 1
    assert f"CSTD{plans[best].cstd[last]}" in table and "yes: free of every placed part" in table
    # another plan of the front, chosen in the menu
    if len(plans) > 1:
        other = (best + 1) % len(plans)
        page.evaluate(
            f"(() => {{ const s = document.getElementById('plan'); s.value = '{other}';"
            " s.dispatchEvent(new Event('change')); })()"
        )
        assert page.evaluate("document.body.dataset.state").startswith(f"{other},")
    # play moves on by itself
    page.evaluate(f"location.hash = '#plan={best}&step=0'")
    frames = page.evaluate("window.asgenViewer.frames")
    page.evaluate("document.getElementById('play').click()")
    page.wait_for("window.asgenViewer.state.step >= 2", timeout=20)
    # and animates: frames keep coming (waited for: a loaded machine draws them slowly)
    assert page.wait_for(f"window.asgenViewer.frames > {frames + 5}", timeout=20) is True
    assert page.problems() == []


@needs_chromium
def test_viewer_shows_a_manual_step_and_a_blocked_step(browser, tmp_path):
    scene, _ = tower()
    shown = ShownPlan(
        order=[0, 1, 2],
        vectors=[DOWN, [np.nan] * 3, DOWN],
        cstd=[0, 4, 5],
        manual=[False, True, False],
        fitness=(3, 10),
        free=[True, True, False],
        blocked_by=((), (), (0,)),
    )
    path = tmp_path / "viewer.html"
    path.write_text(viewer_html(scene, [shown], 0), encoding="utf-8")
    page = browser.page(800, 600)
    page.open(path.as_uri() + "#step=2")
    page.wait_for("window.asgenViewer && window.asgenViewer.ready")
    assert "manual step" in page.evaluate("document.getElementById('caption').textContent")
    assert "deformable" in page.evaluate("document.getElementById('parts').textContent")
    page.evaluate("location.hash = '#step=3&t=0.5'")
    page.wait_for("document.body.dataset.state === '0,3,0.5'")
    assert "NO, blocked by base" in page.evaluate("document.getElementById('info').textContent")
    assert moving_pixels(pixels(page.screenshot())) > 30
    assert page.problems() == []


@needs_chromium
def test_storyboard_has_one_picture_per_step_with_the_moving_part(wrs, browser):
    assembly, relations, front = wrs
    scene = scene_of(assembly, relations)
    plans, best = shown_front(relations, front)
    images = render_storyboard(scene, plans[best], size=(640, 480), browser=browser)
    assert len(images) == scene.n
    arrays = [pixels(png) for png in images]
    for k, image in enumerate(arrays):
        assert image.shape == (480, 640, 3)
        assert not_blank(image), f"step {k + 1} is blank"
        assert moving_pixels(image) > 30, f"step {k + 1} does not show the moving part"
    # the same camera: the first picture's part is placed grey in the last
    assert all(np.abs(a.astype(int) - b.astype(int)).sum() > 0 for a, b in pairwise(arrays))
    sheet = pixels(contact_sheet(images, columns=4, scale=0.5))
    rows = -(-scene.n // 4)
    assert sheet.shape == (rows * 240 + (rows + 1) * 6, 4 * 320 + 5 * 6, 3)


def test_report_without_chromium_says_why_and_makes_the_rest(wrs, monkeypatch):
    assembly, relations, front = wrs
    monkeypatch.setenv("ASGEN_CHROMIUM", "/nonexistent/chromium")
    made = report_files(report_inputs(assembly, relations, front))
    assert len(made.notes) == 1 and "no Chromium found" in made.notes[0]
    assert not any(name.startswith("storyboard") for name in made.files)
    assert {"report.html", "viewer.html", "sequence.glb", "front.png", "cstd.svg"} <= set(
        made.files
    )
    assert "no Chromium found" in made.files["report.html"].decode()


@needs_chromium
def test_whole_report_of_the_belt_drive(wrs, tmp_path):
    assembly, relations, front = wrs
    populations = np.array([p.fitness for p in front.plans] * 3)
    made = report_files(report_inputs(assembly, relations, front, populations, title="WRS"))
    assert made.notes == ()
    n = relations.n
    expected = (
        {f"storyboard-{k:02d}.png" for k in range(1, n + 1)}
        | {
            f"{stem}.{ext}"
            for stem in ("convergence", "front", "neighbourhood", "cstd")
            for ext in ("png", "svg")
        }
        | {"storyboard.png", "sequence.glb", "viewer.html", "report.html"}
    )
    assert set(made.files) == expected
    page = made.files["report.html"].decode()
    for name in relations.names:
        assert f"<td>{name}</td>" in page
    assert page.count('src="data:image/png;base64,') == 4 + n  # plots and storyboard
    assert "06_belt" in page.split("Deformable parts")[1] and "1.1" in page
    assert f"Warnings ({len(relations.warnings)})" in page
    for warning in relations.warnings[:3]:
        assert warning.split("'")[0] in page
    assert len(made.files["viewer.html"]) < 10e6
    for name, data in made.files.items():
        (tmp_path / name).write_bytes(data)
    assert Path(tmp_path / "report.html").stat().st_size > 0
