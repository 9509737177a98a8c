"""The HTML report (qmm.html_report): content, offline, and a real headless browser.

Browser tests (marker ``browser``) load the file from disk in Chromium and
check: no JS errors, the flexion viewer's canvas is not blank (pixel variance
of a screenshot), moving the slider changes the picture, the play button
animates.  They skip with the reason where no browser exists; ``.ci/run``
installs Chromium so CI runs them.
"""
from __future__ import annotations

import html
import re
import time

import numpy as np
import pytest

from algebra.certificate import certify_sequence
from numeric import catalog
from qmm.html_report import build_html_report, write_html_report

from browser import browser_or_skip_reason, chromium, gray, js_errors, wait_for

BLANK_VARIANCE = 20.0      # grey-level variance of a canvas showing a mesh (measured ~200-900; blank: 0)
CHANGED_MEAN_DIFF = 0.2    # mean |grey difference| when the mesh moved (measured ~1.5; same frame: 0)
CURRENT = "document.querySelector('#qmm-flexion .slider-group > text.slider-label').textContent"


@pytest.fixture(scope="module")
def miura():
    s = catalog.get("miura_ori", rows=4, cols=4, n_positions=12)
    return s, certify_sequence(s.positions, s.faces, s.grid_shape)


@pytest.fixture(scope="module")
def report_file(miura, tmp_path_factory):
    s, c = miura
    path = tmp_path_factory.mktemp("html") / "report.html"
    write_html_report(path, s.positions, s.faces, c, title="Miura-ori 4x4", cost_history=[1.0, 1e-3, 1e-9])
    return path


def test_report_is_self_contained(report_file):
    text = report_file.read_text(encoding="utf-8")
    # no script or stylesheet from the network: every <script> is inline
    assert not re.search(r"<script[^>]+src=", text)
    assert not re.search(r"<link[^>]+href=\"https?:", text)
    assert text.count("Plotly.newPlot") >= 4   # flexion, defect, folds, cost
    for heading in ("Verdict", "Flexion", "Certified defect per 3x3 submesh", "Fold angles of the central edges",
                    "Theorem 3.2", "Levenberg-Marquardt cost history"):
        assert f"<h2>{heading}</h2>" in text


def test_report_states_verdict_and_reasons(miura):
    s, c = miura
    text = build_html_report(s.positions, s.faces, c, title="t")
    assert f"qmm-verdict qmm-{c.verdict}" in text
    for r in c.reasons:
        assert html.escape(r) in text


def test_report_without_cost_history_or_positions(miura):
    s, c = miura
    assert "Levenberg-Marquardt" not in build_html_report(s.positions, s.faces, c)
    text = build_html_report(None, s.faces, c)
    assert "qmm-flexion" not in text and "<h2>Theorem 3.2</h2>" in text


def test_report_of_a_rigid_mesh_marks_defects_above_tol():
    s = catalog.get("rigid_skew", rows=4, cols=4, n_positions=5)
    c = certify_sequence(s.positions, s.faces, s.grid_shape)
    assert c.verdict == "rigid"
    text = build_html_report(s.positions, s.faces, c)
    above = sum(1 for sm in c.submeshes if sm.defect_lower > c.tol)
    assert above > 0 and f"{above} certifiably above" in text


_SKIP = browser_or_skip_reason()
needs_browser = pytest.mark.skipif(_SKIP is not None, reason=_SKIP or "")


def _viewer_png(driver):
    from selenium.webdriver.common.by import By
    el = driver.find_element(By.CSS_SELECTOR, "#qmm-flexion")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", el)
    time.sleep(0.3)
    return gray(el.screenshot_as_png)


@pytest.mark.browser
@needs_browser
def test_report_in_headless_chromium(report_file, tmp_path):
    from selenium.webdriver import ActionChains
    from selenium.webdriver.common.by import By
    with chromium(offline=True) as d:
        d.get(report_file.resolve().as_uri())
        assert wait_for(d, "return document.querySelectorAll('#qmm-flexion canvas').length > 0 && "
                           "document.querySelectorAll('.js-plotly-plot').length >= 4"), "plots did not render"
        time.sleep(1.0)
        assert js_errors(d) == []
        assert "WebGL" not in d.find_element(By.CSS_SELECTOR, "#qmm-flexion").text   # plotly's no-WebGL notice
        before = _viewer_png(d)
        assert before.var() > BLANK_VARIANCE, f"viewer looks blank (variance {before.var():.1f})"
        for div in ("qmm-defect", "qmm-folds", "qmm-cost"):      # the other plots drew something too
            el = d.find_element(By.ID, div)
            d.execute_script("arguments[0].scrollIntoView({block: 'center'})", el)
            time.sleep(0.3)
            assert gray(el.screenshot_as_png).var() > BLANK_VARIANCE, f"{div} looks blank"
        d.execute_script("window.scrollTo(0, 0)")
        # drag the slider: click its rail at about 90 % of its length
        rail = d.find_element(By.CSS_SELECTOR, "#qmm-flexion .slider-rail-rect")
        w = rail.size["width"]
        ActionChains(d).move_to_element_with_offset(rail, int(0.4 * w), 0).click().perform()
        assert wait_for(d, "return " + CURRENT + ".trim() !== 'position 0'", 10)
        time.sleep(0.8)
        after = _viewer_png(d)
        diff = np.abs(after - before).mean()
        assert diff > CHANGED_MEAN_DIFF, f"slider did not change the picture (mean difference {diff:.3f})"
        assert js_errors(d) == []


@pytest.mark.browser
@needs_browser
def test_play_button_animates(report_file):
    from selenium.webdriver.common.by import By
    with chromium(offline=True) as d:
        d.get(report_file.resolve().as_uri())
        assert wait_for(d, "return document.querySelectorAll('#qmm-flexion canvas').length > 0")
        time.sleep(0.5)
        buttons = d.find_elements(By.CSS_SELECTOR, "#qmm-flexion .updatemenu-button")
        play = [b for b in buttons if b.text.strip() == "play"]
        assert play, "no play button"
        play[0].click()
        assert wait_for(d, "return " + CURRENT + ".trim() === 'position 11'", 20), "play did not reach the last position"
        assert js_errors(d) == []


def test_report_of_a_strip_plots_interior_edges():
    s = catalog.get("strip_2xn", n=4, n_positions=5)
    c = certify_sequence(s.positions, s.faces, s.grid_shape)
    assert len(c.submeshes) == 0
    text = build_html_report(s.positions, s.faces, c)
    assert "<h2>Fold angles of the interior edges</h2>" in text and 'id="qmm-folds"' in text


def test_report_shows_the_collision_check_when_asked_for():
    s = catalog.get("miura_ori", rows=3, cols=3, n_positions=6)
    c = certify_sequence(s.positions, s.faces, s.grid_shape, collisions=True)
    text = build_html_report(s.positions, s.faces, c)
    assert "<h2>Collisions</h2>" in text and html.escape(c.collisions["summary"]) in text
    assert "<h2>Collisions</h2>" not in build_html_report(s.positions, s.faces,
                                                         certify_sequence(s.positions, s.faces, s.grid_shape))
