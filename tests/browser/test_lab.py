"""Notebooks as a student meets them: opened in JupyterLab, Run All, in headless Chromium.

For each notebook: every code cell ran, no error output, every figure the notebook draws is an image
on the page (decoded, with a width), and where the notebook has sliders, every slider redraws its widget's
figure, and fast: each is moved a few steps by the keyboard and the time from the key press to the widget's
new picture (decoded) is measured in the page; the median must stay under `REDRAW_LIMIT`. Screenshots and
the measured times (`redraw_times.json`) go to the output folder (`build/browser/` under `make browser`).
"""

from __future__ import annotations

import json
import os
import re
import statistics
import time

import nbformat
import pytest
from notebook_cells import drawing_cells

# 00 is the first thing a student opens, 03 the algorithm (its batch stepper), 08 the richest widgets
# (fusion margin and shields replayed, a step slider); 02 and 07 have sliders over plots.
NOTEBOOKS = ["00_quickstart", "02_energy_model", "03_bitstar", "04_meo_bitstar", "07_dqn_training",
             "08_hybrid_navigation"]
# RIVERNAV_BROWSER_NOTEBOOKS="06_dqn_environment 10_colregs" checks other notebooks the same way (a lecturer's own).
NOTEBOOKS = os.environ.get("RIVERNAV_BROWSER_NOTEBOOKS", " ".join(NOTEBOOKS)).split()
WITH_SLIDER = {"02_energy_model", "03_bitstar", "04_meo_bitstar", "07_dqn_training", "08_hybrid_navigation"}
# Issue 24: a widget answers in under 0.3 s on this machine; the browser adds its own round trip and the machine
# is shared, so the test allows 0.5 s for the median of a slider's moves (the kernel-side work is checked
# without a clock in tests/test_teaching_live.py: a move plans and sails nothing).
REDRAW_LIMIT = 0.5
MOVES = 3  # key presses per slider, each one step, all the same way (new values, not the cached one before)
RUN_TIMEOUT = float(os.environ.get("RIVERNAV_BROWSER_TIMEOUT", 600))


def expected_figures(path) -> int:
    """How many code cells draw a figure at top level (a widget's figures live in its own output)."""
    return len(drawing_cells(nbformat.read(path, as_version=4)))


def wait_until(predicate, timeout: float, what: str, poll: float = 0.5):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


def prompts(driver) -> list[str]:
    return driver.execute_script(
        "return [...document.querySelectorAll('.jp-Notebook .jp-CodeCell .jp-InputPrompt')]"
        ".map(e => e.textContent.trim())")


def open_notebook(driver, base, token, name):
    driver.get(f"{base}/lab/tree/{name}.ipynb?reset&token={token}")

    def ready():
        accept_kernel_dialog(driver)
        return driver.execute_script(
            "const s = document.querySelector('.jp-Notebook-ExecutionIndicator');"
            "const bar = document.querySelector('#jp-main-statusbar');"
            "return !!s && s.getAttribute('data-status') === 'idle'"
            " && document.querySelectorAll('.jp-CodeCell').length > 0 && !!bar && /Idle/.test(bar.textContent)")

    wait_until(ready, 120, f"{name} to open with an idle kernel")


def accept_kernel_dialog(driver) -> bool:
    """Lab may ask which kernel to start; the notebook's own (`rivernav`) is preselected."""
    return driver.execute_script(
        "const b = [...document.querySelectorAll('.jp-Dialog .jp-Dialog-button.jp-mod-accept')];"
        "if (b.length) { b[0].click(); return true; } return false;")


def click_run_all(driver):
    from selenium.webdriver.common.by import By

    menu = driver.find_element(By.XPATH, "//div[contains(@class,'lm-MenuBar-itemLabel') and text()='Run']")
    menu.click()
    item = wait_until(lambda: driver.find_elements(
        By.XPATH, "//div[contains(@class,'lm-Menu-itemLabel') and text()='Run All Cells']"), 10, "the Run menu")
    item[0].click()


def started(driver) -> bool:
    accept_kernel_dialog(driver)
    return any(m != "[ ]:" for m in prompts(driver))


def run_all(driver, attempts: int = 3):
    """Run All from the menu; a request sent while the kernel is still connecting is lost, so retry."""
    for _ in range(attempts):
        click_run_all(driver)
        try:
            wait_until(lambda: started(driver), 30, "the first cell to start")
            return
        except AssertionError:
            continue
    raise AssertionError(f"Run All did not start any cell in {attempts} attempts")


def kernel_status(driver) -> str:
    return driver.execute_script(
        "const s = document.querySelector('.jp-Notebook-ExecutionIndicator');"
        "return s ? s.getAttribute('data-status') : 'missing'")


def finished(driver) -> bool:
    accept_kernel_dialog(driver)
    marks = prompts(driver)
    return bool(marks) and all(re.fullmatch(r"\[\d+\]:", m) for m in marks) and kernel_status(driver) == "idle"


def settled(driver, quiet: float = 15.0):
    """True once every cell ran, or once the kernel has been idle with nothing queued for `quiet` s
    (Run All stops at a cell that raises, leaving the cells below unrun)."""
    state = {"since": None}

    def check() -> bool:
        if finished(driver):
            return True
        idle = kernel_status(driver) == "idle" and "[*]:" not in prompts(driver)
        if not idle:
            state["since"] = None
            return False
        state["since"] = state["since"] or time.monotonic()
        return time.monotonic() - state["since"] > quiet

    return check


def rendered_images(driver) -> list[dict]:
    return driver.execute_script(
        "return [...document.querySelectorAll('.jp-Notebook .jp-OutputArea-output img')]"
        ".map(i => ({w: i.naturalWidth, src: i.src.slice(-64), widget: !!i.closest('.widget-output')}))")


def error_outputs(driver) -> list[str]:
    return driver.execute_script(
        "return [...document.querySelectorAll('.jp-Notebook .jp-OutputArea-output')]"
        ".filter(e => e.getAttribute('data-mime-type') === 'application/vnd.jupyter.error'"
        " || e.querySelector('[data-mime-type=\"application/vnd.jupyter.error\"]'))"
        ".map(e => e.textContent.slice(0, 400))")


ARM_REDRAW = """
const handle = arguments[0];
const area = handle.closest('.jp-OutputArea-output');
// The widget's picture: an Image the kernel refills, or the one a Stack shows (the browser swaps the element).
const shown = () => area ? [...area.querySelectorAll('img')].filter(i => i.offsetParent !== null).pop() : null;
window.__rivernavRedraw = new Promise(resolve => {
  const before = shown();
  if (!before) { resolve(null); return; }
  const beforeSrc = before.src;
  let pressed = null;
  handle.addEventListener('keydown', () => { pressed = pressed ?? performance.now(); }, {capture: true, once: true});
  const watch = new MutationObserver(async () => {
    const now = shown();
    if (!now || (now === before && now.src === beforeSrc)) return;
    watch.disconnect();
    try { await now.decode(); } catch (e) { resolve(null); return; }
    resolve(pressed === null ? null : (performance.now() - pressed) / 1000);
  });
  watch.observe(area, {subtree: true, childList: true, attributes: true, attributeFilter: ['src', 'style', 'class']});
  setTimeout(() => { watch.disconnect(); resolve(null); }, 60000);
});
"""


def slider_direction(driver, handle):
    """The arrow key that has more room: right unless the handle sits in the upper half of its range."""
    from selenium.webdriver.common.keys import Keys

    now, low, high = (float(handle.get_attribute(a) or 0) for a in ("aria-valuenow", "aria-valuemin",
                                                                      "aria-valuemax"))
    return Keys.ARROW_RIGHT if high - now >= now - low else Keys.ARROW_LEFT


def time_redraw(driver, handle, key) -> float | None:
    """Seconds from one key press on `handle` to its widget's new picture, decoded (None: no new picture)."""
    driver.execute_script(ARM_REDRAW, handle)
    handle.send_keys(key)
    driver.set_script_timeout(90)
    return driver.execute_async_script("window.__rivernavRedraw.then(arguments[arguments.length - 1]);")


def time_every_slider(driver) -> dict[str, list | None]:
    """For every slider on the page: the redraw time of each of `MOVES` one-step moves (None: one never redrew)."""
    from selenium.webdriver.common.by import By

    times = {}
    handles = driver.find_elements(By.CSS_SELECTOR, ".jp-Notebook .widget-slider .noUi-handle")
    for i, handle in enumerate(handles):
        label = driver.execute_script(
            "const s = arguments[0].closest('.widget-slider');"
            "const d = s && s.querySelector('.widget-label');"
            "return d ? d.textContent.trim() : '';", handle) or f"slider {i}"
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", handle)
        handle.click()  # focus; a click on the handle itself does not move it
        wait_until(lambda: finished(driver), 60, "the kernel to settle after the click", poll=0.2)
        key = slider_direction(driver, handle)
        moves = []
        for _ in range(MOVES):
            moves.append(time_redraw(driver, handle, key))
            if moves[-1] is None:
                break
        times[f"{i}: {label}"] = moves if None not in moves else None
    return times


def record_times(out_dir, name: str, times: dict) -> None:
    """Add this notebook's redraw times to `redraw_times.json` in the output folder (one file per run)."""
    path = out_dir / "redraw_times.json"
    table = json.loads(path.read_text()) if path.exists() else {}
    table[name] = {k: (None if v is None else {"seconds": [round(t, 3) for t in v],
                                               "median": round(statistics.median(v), 3)}) for k, v in times.items()}
    path.write_text(json.dumps(table, indent=1))


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_in_jupyterlab(name, lab, browser, out_dir):
    base, token, work = lab
    drawing = expected_figures(work / f"{name}.ipynb")
    open_notebook(browser, base, token, name)
    run_all(browser)
    try:
        wait_until(settled(browser), RUN_TIMEOUT, f"every cell of {name} to run")
    finally:
        browser.save_screenshot(str(out_dir / f"{name}_end.png"))
    assert not error_outputs(browser), f"{name} shows errors: {error_outputs(browser)}"
    try:  # the kernel flickers busy while widgets open their comms: give it a moment to settle
        wait_until(lambda: finished(browser), 30, f"{name}'s kernel to settle", poll=1.0)
    except AssertionError:
        raise AssertionError(f"{name}: not every code cell ran: prompts {prompts(browser)}, "
                             f"kernel {kernel_status(browser)}") from None
    images = [i for i in rendered_images(browser) if not i["widget"]]
    assert images, f"{name} shows no figure at all"
    assert all(i["w"] > 0 for i in images), f"{name} has images that did not decode"
    assert len(images) >= drawing, f"{name} draws {drawing} figures but the page shows {len(images)}"
    first = browser.find_element("css selector", ".jp-Notebook .jp-OutputArea-output img")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'});", first)
    browser.save_screenshot(str(out_dir / f"{name}_figure.png"))
    last = browser.find_elements("css selector", ".jp-Notebook .jp-OutputArea-output img")[-1]
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'});", last)
    browser.save_screenshot(str(out_dir / f"{name}_last_figure.png"))  # 00: the voyage's animation
    if name in WITH_SLIDER:
        time.sleep(2)  # let the widgets' first views render
        times = time_every_slider(browser)
        record_times(out_dir, name, times)
        browser.save_screenshot(str(out_dir / f"{name}_widget.png"))
        assert times, f"{name} shows no slider"
        slow = {k: v for k, v in times.items() if v is None or statistics.median(v) > REDRAW_LIMIT}
        assert not slow, (f"{name}: sliders whose widget did not redraw (None) or took a median over "
                          f"{REDRAW_LIMIT} s: {slow}")
