"""A real headless browser for tests (Chromium from the system packages via selenium).

:func:`browser_or_skip_reason` says why no browser can run here (then the
tests marked ``browser`` skip with that reason); ``.ci/run`` installs Chromium
and its driver where they are missing, so CI runs them.  Nothing here
downloads a browser: the driver is the system ``chromedriver``.
"""
from __future__ import annotations

import importlib.util
import io
import os
import shutil
import time
from contextlib import contextmanager

import numpy as np

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
ERROR_HOOK = ("window.__qmm_errors = [];"
              "window.addEventListener('error', e => window.__qmm_errors.push(String(e.message)));"
              "window.addEventListener('unhandledrejection', e => window.__qmm_errors.push(String(e.reason)));")


def _binary():
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def browser_or_skip_reason():
    """None when a browser can run, else the reason (for ``pytest.skip``).

    With ``QMM_REQUIRE_BROWSER=1`` (set by ``.ci/run``) it is always None, so
    a missing browser fails the tests in CI instead of skipping them."""
    if os.environ.get("QMM_REQUIRE_BROWSER") == "1":
        return None
    if importlib.util.find_spec("selenium") is None:
        return "selenium is not installed (pip install '.[test]')"
    if _binary() is None:
        return "no Chromium here (apt-get install chromium chromium-driver; .ci/run does it)"
    if shutil.which("chromedriver") is None:
        return "no chromedriver here (apt-get install chromium-driver; .ci/run does it)"
    return None


@contextmanager
def chromium(width: int = 1280, height: int = 1000, offline: bool = False):
    """A headless Chromium (software WebGL by SwiftShader) that records JS errors;
    ``offline=True`` resolves no host name, so a page needing the network fails."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = _binary()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
              "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", f"--window-size={width},{height}"):
        opts.add_argument(a)
    if offline:
        opts.add_argument("--host-resolver-rules=MAP * ~NOTFOUND")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    try:
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": ERROR_HOOK})
        yield driver
    finally:
        driver.quit()


def js_errors(driver) -> list:
    """Uncaught JS errors and SEVERE console messages since the page loaded."""
    errs = list(driver.execute_script("return window.__qmm_errors || []"))
    errs += [m["message"] for m in driver.get_log("browser") if m.get("level") == "SEVERE"]
    return errs


def gray(png: bytes) -> np.ndarray:
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)


def wait_for(driver, script: str, timeout: float = 30.0) -> bool:
    """Poll ``script`` (JS returning a truthy value) until true or ``timeout``."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        if driver.execute_script(script):
            return True
        time.sleep(0.2)
    return False


def full_page_png(driver) -> bytes:
    import base64
    shot = driver.execute_cdp_cmd("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True})
    return base64.b64decode(shot["data"])
