"""The playground in a real browser: Playwright drives the system's Chromium
(``/usr/bin/chromium``, Debian's ``chromium``; Playwright's own browser download is not
used) against a running ``prfplan serve``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
EXAMPLES = Path(__file__).resolve().parents[2] / "src" / "prfplan" / "examples"

if not CHROMIUM.exists():
    pytest.skip("no /usr/bin/chromium (Debian package chromium; .ci/run installs it)",
                allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser, live_server):
    """A fresh page on the playground, failing the test on any page or console error."""
    context = browser.new_context(viewport={"width": 1400, "height": 860},
                                  accept_downloads=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(f"page error: {exc}"))
    page.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error"
            else None)
    page.goto(live_server + "/")
    page.wait_for_selector("[data-testid=example-select] option", state="attached")
    yield page
    context.close()
    assert errors == []


def status_is(page, pattern: str, timeout: float = 60_000) -> None:
    page.wait_for_function(
        "p => new RegExp(p).test(document.querySelector('[data-testid=status]').textContent)",
        arg=pattern, timeout=timeout)


def pick(page, name: str) -> None:
    page.select_option("[data-testid=example-select]", name)
    status_is(page, "^loaded ")


def blue_pixels(page) -> int:
    """Canvas pixels of the curve's colour (#2563eb)."""
    return page.evaluate("""() => {
        const c = document.querySelector('[data-testid=canvas]');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let k = 0; k < d.length; k += 4)
            if (Math.abs(d[k] - 37) < 12 && Math.abs(d[k + 1] - 99) < 12 &&
                Math.abs(d[k + 2] - 235) < 12) n++;
        return n;
    }""")


def test_pick_plan_simulate_download(page, live_server, http, tmp_path):
    pick(page, "two_obstacles")
    before = blue_pixels(page)
    page.click("[data-testid=plan-button]")
    status_is(page, "^ok: ")
    metrics = page.inner_text("[data-testid=metrics]")
    _, expected = http(live_server + "/api/plan", json.dumps(
        yaml.safe_load((EXAMPLES / "two_obstacles.yaml").read_text())).encode())
    assert "status\tok" in metrics
    assert f"curve length\t{expected['metrics']['curve_length']:.3f} m" in metrics
    assert blue_pixels(page) > before + 300  # the curve is drawn

    with page.expect_download() as download:
        page.click("[data-download=plan][data-format=csv]")
    csv = Path(download.value.path()).read_text()
    assert csv.splitlines()[0] == "x,y,yaw,s,curvature"
    assert len(csv.splitlines()) == len(expected["curve"]) + 1

    pick(page, "hidden_obstacle")
    page.click("[data-testid=simulate-button]")
    status_is(page, "^run reached: ")
    assert "replan (blocked)" in page.inner_text("#events")
    assert "status\treached" in page.inner_text("[data-testid=metrics]")
    page.locator("#scrub").evaluate(
        "el => { el.value = 1000; el.dispatchEvent(new Event('input')); }")
    end = page.evaluate("state.sim.trajectory.t.at(-1)")
    assert page.inner_text("#clock") == f"{end:.2f} / {end:.2f} s"
    shot = tmp_path / "playground.png"
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 20_000


def test_drawn_obstacle_changes_the_plan(page):
    pick(page, "free_4x3")
    page.select_option("#curve", "bezier")  # the paper's pipeline: its 35 paths
    page.select_option("#legs", "manhattan")
    page.click("[data-testid=plan-button]")
    status_is(page, "^ok: ")
    assert "feasible paths\t35" in page.inner_text("[data-testid=metrics]")
    page.click("[data-tool=circle]")
    box = page.locator("[data-testid=canvas]").bounding_box()
    assert box is not None
    cx, cy = page.evaluate("px([2, 1.5])")
    ex, _ = page.evaluate("px([2.45, 1.5])")
    page.mouse.move(box["x"] + cx, box["y"] + cy)
    page.mouse.down()
    page.mouse.move(box["x"] + ex, box["y"] + cy, steps=4)
    page.mouse.up()
    circle = page.evaluate("state.scenario.obstacles")
    assert len(circle) == 1 and circle[0]["type"] == "circle"
    assert circle[0]["center"] == pytest.approx([2, 1.5], abs=0.02)
    assert circle[0]["radius"] == pytest.approx(0.45, abs=0.02)
    status_is(page, "^edited")
    page.click("[data-testid=plan-button]")
    status_is(page, "^ok: ")
    feasible = page.evaluate("state.plan.metrics.feasible_paths")
    assert 0 < feasible < 35  # the paths through the grown circle are gone

    def at(x: float, y: float) -> tuple[float, float]:
        u, v = page.evaluate(f"px([{x}, {y}])")
        return box["x"] + u, box["y"] + v

    page.click("[data-tool=rectangle]")
    page.mouse.move(*at(0.6, 2.2))
    page.mouse.down()
    page.mouse.move(*at(1.4, 2.8), steps=4)
    page.mouse.up()
    page.click("[data-tool=polygon]")
    for x, y in ((2.6, 0.4), (3.4, 0.4), (3.0, 1.0)):
        page.mouse.click(*at(x, y))
    page.mouse.dblclick(*at(3.0, 1.0))
    shapes = page.evaluate("state.scenario.obstacles")
    assert [o["type"] for o in shapes] == ["circle", "rectangle", "polygon"]
    assert shapes[1]["min"] == pytest.approx([0.6, 2.2], abs=0.02)
    np.testing.assert_allclose(shapes[2]["points"], [[2.6, 0.4], [3.4, 0.4], [3.0, 1.0]],
                               atol=0.02)
    page.click("[data-testid=plan-button]")
    status_is(page, "^ok: ")
    assert page.evaluate("state.plan.metrics.feasible_paths") < feasible


def test_an_uploaded_ros_map_plans(page):
    maps = EXAMPLES / "maps"
    page.set_input_files("#upload", [str(maps / "small_lab.yaml"), str(maps / "small_lab.pgm")])
    status_is(page, "^uploaded small_lab.yaml \\(120 x 80 cells\\)")
    assert page.evaluate("state.map.cells.length") == 120 * 80
    page.click("[data-testid=plan-button]")
    status_is(page, "^ok: ")
    plan = page.evaluate("state.plan")
    assert plan["status"] == "ok"
    assert plan["curve"][0] == page.evaluate("state.scenario.start")
