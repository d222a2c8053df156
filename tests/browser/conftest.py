"""A real JupyterLab from this venv on a loopback port, and headless Chromium driven by Selenium.

The notebooks are copied into the output folder first, so running them in the browser (and Lab's
autosave) never touches the sources. Without Chromium the tests skip with how to install it; under
`CI=true` its absence fails the run instead.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
INSTALL_HINT = "install them with: sudo apt-get install -y chromium chromium-driver"


def pytest_addoption(parser):
    parser.addoption("--browser-out", default="build/browser", help="folder for the notebook copies and screenshots")
    parser.addoption("--book-notebooks", default=None,
                     help="executed notebooks to build the course book from (make test: build/test-notebooks)")


def _require_chromium():
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if not missing:
        return
    message = f"the browser check needs {' and '.join(missing)}; {INSTALL_HINT}"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message)
    pytest.skip(message)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def out_dir(request) -> Path:
    path = Path(request.config.getoption("--browser-out")).resolve()
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture(scope="session")
def lab_dir(out_dir) -> Path:
    """Where this process's JupyterLab keeps its notebook copies, settings and log: the output folder itself, or
    under pytest-xdist (`make browser` runs two workers) a folder of each worker's own, so two Labs never share one."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    path = out_dir / f"lab-{worker}" if worker else out_dir
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture(scope="session")
def lab(lab_dir):
    """Start JupyterLab on a copy of the notebooks; yields (base_url, token, notebook folder)."""
    _require_chromium()
    work = lab_dir / "notebooks"
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(ROOT / "notebooks", work)
    settings = lab_dir / "lab-settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True, exist_ok=True)
    # Every cell stays in the page (no virtual scrolling), so the check can see all outputs.
    (settings / "tracker.jupyterlab-settings").write_text(json.dumps({"windowingMode": "none"}))
    news = lab_dir / "lab-settings" / "@jupyterlab" / "apputils-extension"
    news.mkdir(parents=True, exist_ok=True)
    (news / "notification.jupyterlab-settings").write_text(json.dumps({"fetchNews": "false"}))
    port, token = _free_port(), secrets.token_hex(16)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    cmd = [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
           f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={work}",
           f"--LabApp.user_settings_dir={lab_dir / 'lab-settings'}",
           f"--LabApp.workspaces_dir={lab_dir / 'lab-workspaces'}", "--ServerApp.disable_check_xsrf=False"]
    if os.geteuid() == 0:
        cmd.append("--allow-root")
    log = open(lab_dir / "jupyterlab.log", "w")
    server = subprocess.Popen(cmd, cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        _wait_for(f"{base}/api/status?token={token}", server, lab_dir / "jupyterlab.log")
        yield base, token, work
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


def _wait_for(url: str, server: subprocess.Popen, log: Path, timeout: float = 90.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if server.poll() is not None:
            pytest.fail(f"JupyterLab exited with {server.returncode}; see {log}")
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.5)
    pytest.fail(f"JupyterLab did not answer within {timeout:.0f} s; see {log}")


@pytest.fixture(scope="session")
def browser(lab):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--window-size=1400,1000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()
