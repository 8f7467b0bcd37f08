"""The live view in a real browser (headless Chromium driven by Selenium): the page loads, a fix
clicked on it is the fix `ledloc localize --json` reports for the same pose and seed, dragging and
turning the robot sets the next fix's true pose, a fault toggle shows its finding, a malformed
websocket message leaves the page working, and the floor is redrawn >= 20 times a second during a
fix at the default rate. Screenshots go to build/view/ on every run."""

from __future__ import annotations

import json
import math
import tempfile

import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

from ledloc.board.description import Board
from ledloc.commands.view.messages import FAULT_TOGGLES
from ledloc.runs.poses import default_pose

from .conftest import SCREENSHOTS, SEED, localize_json

pytestmark = [pytest.mark.emulator_only, pytest.mark.board_independent]

FIX_WAIT_S = 30.0  # a fix at the default rate takes ~4 s of wall time on rev-a, ~6 s on rev-b
MIN_UPDATES_PER_S = 20.0  # the figure
MARGIN = 2  # pitches drawn around the floor (static/view.js)


def js(driver, script: str):  # noqa: ANN001, ANN201
    return driver.execute_script(script)


def state(driver) -> dict:  # noqa: ANN001
    return js(driver, "return window.ledlocView.state")


def wait(driver, what: str, condition, timeout: float = FIX_WAIT_S):  # noqa: ANN001, ANN201
    return WebDriverWait(driver, timeout).until(lambda d: condition(d), message=f"waiting for {what}")


def screenshot(driver, name: str) -> None:  # noqa: ANN001
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    driver.save_screenshot(str(SCREENSHOTS / f"{name}.png"))


def send(driver, message: dict) -> None:  # noqa: ANN001
    driver.execute_script("window.ledlocView.socket.send(arguments[0])", json.dumps(message))


@pytest.fixture
def page(browser, view, board: Board):  # noqa: ANN001, ANN201
    """The page, loaded, on a bench put back as it started: default pose, pipeline, no faults, 1x."""
    browser.get(view.url)
    wait(browser, "the page to connect", lambda d: js(d, "return !!(window.ledlocView.hello && "
                                                        "window.ledlocView.state)"), 10)
    pose = default_pose(board)
    for message in ({"type": "pose", "x": pose.x, "y": pose.y, "heading": pose.heading_deg},
                    {"type": "settings", "strategy": "gray", "estimator": None},
                    {"type": "faults", "kinds": []}, {"type": "rate", "rate": 1.0},
                    {"type": "pause", "paused": False}):
        send(browser, message)
    wait(browser, "the bench as it started", lambda d: state(d)["pose"]["x"] == pose.x
         and not state(d)["faults"] and state(d)["rate"] == 1.0 and not state(d)["running"], 10)
    return browser


def run_fix(driver, midway: str | None = None) -> dict:  # noqa: ANN001
    """Click "Run fix"; the fix the page then shows. With `midway`, a screenshot of that name is taken
    once the floor shows a pattern."""
    before = js(driver, "return window.ledlocView.lastFix ? window.ledlocView.lastFix.n : 0")
    driver.find_element(By.ID, "run-fix").click()
    if midway:
        wait(driver, "a lit floor", lambda d: js(d, "const v = window.ledlocView; return v.state.running && "
                                                    "v.lastFrame && /[^0]/.test(v.lastFrame.leds)"))
        screenshot(driver, midway)
    wait(driver, "the fix's result", lambda d: d.find_element(By.ID, "fix-number").text == str(before + 1))
    return js(driver, "return window.ledlocView.lastFix")


def cells(driver, *ids: str) -> list[str]:  # noqa: ANN001
    return [driver.find_element(By.ID, i).text for i in ids]


def assert_page_shows(driver, board: Board, expected: dict) -> None:  # noqa: ANN001
    """The page's Fig. 14 table against `ledloc localize --json`'s report of the same fix."""
    true, est = expected["true"], expected["estimate"]
    assert cells(driver, "true-x", "true-y", "true-h") == [f"{true['x']:.3f}", f"{true['y']:.3f}",
                                                            f"{true['heading']:.2f}"]
    assert cells(driver, "est-x", "est-y", "est-h") == [f"{est['x']:.3f}", f"{est['y']:.3f}",
                                                        f"{est['heading']:.2f}"]
    assert driver.find_element(By.ID, "err-pos").text.startswith(f"{expected['error_mm']:.2f} mm")
    # each LDR: where it is (the board file's ring at the true pose) and where the search put it
    robot, pitch = board.robot, board.matrix.pitch_mm
    rows = driver.find_elements(By.CSS_SELECTOR, "#ldr-table tbody tr")
    assert len(rows) == robot.sensor_count
    for k, (row, sensor) in enumerate(zip(rows, expected["sensors"], strict=True)):
        a = math.radians(robot.sensor0_angle_deg + k * 360 / robot.sensor_count + true["heading"])
        actual = (true["x"] + robot.sensor_radius_mm / pitch * math.cos(a),
                  true["y"] + robot.sensor_radius_mm / pitch * math.sin(a))
        got = [c.text for c in row.find_elements(By.TAG_NAME, "td")]
        assert got[1] == f"{actual[0]:.3f}, {actual[1]:.3f}", f"LDR {k}'s actual position"
        point = sensor["point"]
        assert got[2] == ("-" if point is None else f"{point[0]:.3f}, {point[1]:.3f}"), f"LDR {k}'s estimate"
        if point is not None:
            assert got[3] == f"{math.dist(actual, point) * pitch:.2f}", f"LDR {k}'s error"
        assert got[4] == sensor["status"]


def test_a_fix_on_the_page_is_the_fix_localize_reports_and_the_floor_keeps_up(page, board: Board) -> None:  # noqa: ANN001
    screenshot(page, "page")
    fix = run_fix(page, midway="running")
    screenshot(page, "fix")
    expected = localize_json(board)
    assert fix["report"]["status"] == expected["status"] == "ok"
    assert_page_shows(page, board, expected)
    stats = js(page, "return window.ledlocView.stats")
    span_s = (stats["runLast"] - stats["runFirst"]) / 1000
    updates = (stats["running"] - 1) / span_s
    (SCREENSHOTS / "updates.json").write_text(json.dumps(
        {"board": board.revision, "updates_per_s": updates, "frames": stats["running"], "span_s": span_s}))
    print(f"\n{board.revision}: {updates:.1f} floor updates/s over {span_s:.2f} s of a fix at the default "
          "rate")
    assert updates >= MIN_UPDATES_PER_S, f"{updates:.1f} updates/s during a fix at the default rate"


def test_dragging_and_turning_the_robot_sets_the_pose_the_next_fix_uses(page, board: Board) -> None:  # noqa: ANN001
    Select(page.find_element(By.ID, "rate")).select_by_visible_text("max")
    floor = page.find_element(By.ID, "floor")
    px_per_pitch = floor.size["width"] / (board.matrix.cols + 2 * MARGIN)
    start = state(page)["pose"]
    body = page.find_element(By.ID, "robot-body")
    ActionChains(page).click_and_hold(body).move_by_offset(-40, 30).move_by_offset(-20, 10) \
        .release().perform()
    moved = wait(page, "the moved pose", lambda d: state(d)["pose"] if state(d)["pose"]["x"] != start["x"]
                 else None, 5)
    assert moved["x"] == pytest.approx(start["x"] - 60 / px_per_pitch, abs=0.05)
    assert moved["y"] == pytest.approx(start["y"] - 40 / px_per_pitch, abs=0.05)  # row 0 at the bottom
    handle = page.find_element(By.ID, "heading-handle")
    # the handle sits at 1.25 robot radii along the heading: take it a quarter turn counter-clockwise
    radius = 1.25 * board.robot.diameter_mm / 2 / board.matrix.pitch_mm * px_per_pitch
    h = math.radians(moved["heading"])
    dx = radius * (math.cos(h + math.pi / 2) - math.cos(h))
    dy = -radius * (math.sin(h + math.pi / 2) - math.sin(h))
    ActionChains(page).click_and_hold(handle).move_by_offset(round(dx), round(dy)).release().perform()
    turned = wait(page, "the turned pose", lambda d: state(d)["pose"]
                  if state(d)["pose"]["heading"] != moved["heading"] else None, 5)
    assert (turned["x"], turned["y"]) == (moved["x"], moved["y"])
    assert turned["heading"] == pytest.approx(moved["heading"] + 90, abs=2)
    fix = run_fix(page)
    assert fix["report"]["true"] == turned
    expected = localize_json(board, f"--pose={turned['x']},{turned['y']},{turned['heading']}")
    assert_page_shows(page, board, expected)
    screenshot(page, "dragged")


def test_a_fault_toggle_shows_its_finding(page, board: Board) -> None:  # noqa: ANN001
    Select(page.find_element(By.ID, "rate")).select_by_visible_text("max")
    page.find_element(By.CSS_SELECTOR, "input[data-kind='latch-stuck']").click()
    wait(page, "the toggle on the bench", lambda d: state(d)["faults"] == ["latch-stuck"], 10)
    fix = run_fix(page)
    screenshot(page, "fault")
    plan = {"seed": SEED, "fault": [{"kind": "latch-stuck", **FAULT_TOGGLES["latch-stuck"]}]}
    with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
        json.dump(plan, f)
        f.flush()
        expected = localize_json(board, "--faults", f.name)
    assert fix["report"]["findings"] == expected["findings"]
    kinds = {f["kind"] for f in expected["findings"]}
    assert "stray-light" in kinds, "a latch output stuck HIGH lights its row in the dark check frame"
    shown = [d.text for d in page.find_elements(By.CSS_SELECTOR, "#findings .finding")]
    assert shown == [f"LDR {f['ldr']}: {f['kind']} at {f['point'][0]:.3f}, {f['point'][1]:.3f}"
                     if f["point"] else f"LDR {f['ldr']}: {f['kind']} at -" for f in expected["findings"]]
    assert page.find_element(By.ID, "fix-status").text.startswith(expected["status"])
    assert "latch-stuck" in page.find_element(By.CSS_SELECTOR, "#history tbody tr").text


def test_a_malformed_websocket_message_leaves_the_page_working(page, board: Board) -> None:  # noqa: ANN001
    js(page, "window.ledlocView.socket.send('{\"type\": \"pose\", \"x\": \"left\"')")
    wait(page, "the error reply", lambda d: d.find_elements(By.CSS_SELECTOR, "#errors div"), 5)
    assert "not JSON" in page.find_element(By.CSS_SELECTOR, "#errors div").text
    assert page.find_element(By.ID, "connection").text == "live"
    Select(page.find_element(By.ID, "rate")).select_by_visible_text("max")
    fix = run_fix(page)
    assert fix["report"]["status"] == "ok"
    assert page.find_element(By.ID, "connection").text == "live"
