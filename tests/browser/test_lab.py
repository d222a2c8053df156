"""Notebooks as a student meets them: opened in JupyterLab, Run All, in headless Chromium.

For each notebook: every code cell ran, no error output, every figure the notebook draws is an image
on the page (decoded, with a width), and where the notebook has a slider, moving it changes what the
widget shows. Screenshots go to the output folder (`build/browser/` under `make browser`).
"""

from __future__ import annotations

import os
import re
import time

import nbformat
import pytest
from notebook_cells import drawing_cells

# 00 is the first thing a student opens, 03 the algorithm (its batch stepper), 08 the richest widgets
# (fusion margin and shields replayed, a step slider); 02 and 07 have sliders over plots.
NOTEBOOKS = ["00_quickstart", "02_energy_model", "03_bitstar", "07_dqn_training", "08_hybrid_navigation"]
# RIVERNAV_BROWSER_NOTEBOOKS="06_dqn_environment 10_colregs" checks other notebooks the same way (a lecturer's own).
NOTEBOOKS = os.environ.get("RIVERNAV_BROWSER_NOTEBOOKS", " ".join(NOTEBOOKS)).split()
WITH_SLIDER = {"02_energy_model", "03_bitstar", "07_dqn_training", "08_hybrid_navigation"}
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


def widget_view(driver) -> str:
    """What the first slider's widget shows: its images (an Output's figures or an Image widget) and its
    output text; not the slider's own readout, which changes whatever the callback does."""
    return driver.execute_script(
        "const h = document.querySelector('.jp-Notebook .widget-slider .noUi-handle');"
        "const area = h && h.closest('.jp-OutputArea');"
        "if (!area) return '';"
        "const imgs = [...area.querySelectorAll('img')].map(i => i.src.length + ':' + i.src.slice(-200));"
        "const text = [...area.querySelectorAll('.widget-output pre, .widget-output .jp-RenderedMarkdown')]"
        "  .map(p => p.textContent);"
        "return imgs.concat(text).join('|');")


def move_first_slider(driver, steps: int = 3):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    handle = driver.find_element(By.CSS_SELECTOR, ".jp-Notebook .widget-slider .noUi-handle")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", handle)
    handle.click()
    for _ in range(steps):
        handle.send_keys(Keys.ARROW_RIGHT)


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
        before = widget_view(browser)
        move_first_slider(browser)
        wait_until(lambda: widget_view(browser) not in ("", before) and finished(browser), 120,
                   f"{name}'s widget to redraw after the slider moved")
        browser.save_screenshot(str(out_dir / f"{name}_widget.png"))
