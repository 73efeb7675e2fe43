"""The pick's timeline and 3D view in a real browser: JupyterLab 4 in headless Debian Chromium, offline.

Chromium is started with a proxy that answers nothing, so any request that leaves localhost fails:
the slider, the frames and the 3D view must all come from the Jupyter server and the kernel.
Screenshots go to the session's ``browser-artifacts`` folder; with ``GRASPLAB_UPDATE_DOCS=1`` they
also replace ``docs/pick-timeline.png`` and ``docs/pick-3d-view.png``.
Run alone with ``python -m pytest -m browser tests/e2e/test_browser_viewer.py``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from urllib.parse import urlparse

import nbformat
import pytest

import browser_support
from browser_support import chromium, chromium_installed, jupyter_lab, save_png, wait_for  # noqa: F401
from helpers import REPO

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.timeout(3600)]

# Everything but loopback goes to a proxy on a port where nothing listens: the browser is offline.
OFFLINE_FLAGS = ("--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=127.0.0.1;localhost")
NOTEBOOK = "pick_view.ipynb"
PAGE_TIMEOUT = 300.0  # s for the page or the kernel to answer one gesture: a bound for a hang, not a speed
PICK = '''\
import grasplab
from autograder.assignments.lab07_01 import reference
from grasplab import object_size
from grasplab.plots import PickRecorder
from grasplab.timeline import PickTimeline

model, data = grasplab.load_scene()
pre, grasp, _ = reference.generate_top_grasp(data.xpos[model.body("target_object").id].copy(), object_size(model))
controller = reference.GripperController(model, data)
with PickRecorder(model, data) as recording:
    reference.execute_pick(controller, pre, grasp)
'''
SHOW = """\
import json, pathlib
timeline = PickTimeline(model, recording)
timeline.view.observe(lambda change: pathlib.Path("camera.json").write_text(json.dumps(change["new"])), "camera")
timeline"""
TIMELINE = ".jp-NotebookPanel:not(.lm-mod-hidden) .grasplab-timeline"

_PAGE_JS = """
const box = document.querySelector(arguments[0]);
if (!box) return null;
const img = box.querySelector('img');
const view = box.querySelector('.grasplab-view3d');
const html = Array.from(box.querySelectorAll('.widget-html-content')).map(e => e.innerText).join(' | ');
return {frame: img ? img.src : '', readout: html, state: view ? view.dataset.state || '' : '',
        step: view ? view.dataset.step || '' : '', sent: view ? view.dataset.sent || '' : '',
        azimuth: view ? parseFloat(view.dataset.azimuth) : null,
        canvas: view ? view.querySelectorAll('canvas').length : 0};
"""


@pytest.fixture
def artifacts(tmp_path_factory) -> Path:
    chosen = os.environ.get("GRASPLAB_BROWSER_ARTIFACTS")
    path = Path(chosen) if chosen else tmp_path_factory.getbasetemp() / "browser-artifacts"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _keep(shot: Path, name: str) -> None:
    if os.environ.get("GRASPLAB_UPDATE_DOCS") == "1":
        shutil.copyfile(shot, REPO / "docs" / name)


def _page(driver) -> dict | None:
    return driver.execute_script(_PAGE_JS, TIMELINE)


def _off_server(driver, port: int) -> list[str]:
    """Every resource the page loaded from anywhere but the Jupyter server (blob: and data: are local)."""
    urls = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    return [u for u in urls if urlparse(u).scheme in ("http", "https", "ws", "wss")
            and (urlparse(u).hostname, urlparse(u).port) != ("127.0.0.1", port)]


def _run_all(driver, *, timeout: float = 900.0) -> None:
    """Run → Run All Cells, then check that both cells ran and the kernel is idle."""
    from lab_page import run_and_wait

    state = run_and_wait(driver, "Run", "runmenu:run-all", timeout=timeout)
    assert all(c.count for c in state), f"Run All left cells unrun: {[c.prompt for c in state]}"


def test_timeline_slider_and_3d_view_work_offline(tmp_path, artifacts, monkeypatch):
    """In JupyterLab with no network, does moving the slider change the frame, the readout and the 3D pose,
    and does dragging the 3D view orbit it and tell the kernel where the camera went?"""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    from lab_page import hide_left_sidebar, open_notebook

    folder = tmp_path / "work"
    folder.mkdir()
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in (PICK, SHOW)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, folder / NOTEBOOK)
    monkeypatch.setattr(browser_support, "CHROMIUM_FLAGS", browser_support.CHROMIUM_FLAGS + OFFLINE_FLAGS)
    with (jupyter_lab(folder, tmp_path / "lab-state", env={"PYTHONPATH": str(REPO)}) as lab,
          chromium(tmp_path / "chromium-profile", height=1200) as driver):
        open_notebook(driver, lab.url(f"lab/tree/{NOTEBOOK}"), 2)
        try:
            _run_all(driver)
        finally:
            save_png(driver.get_screenshot_as_png(), artifacts / "pick-view-run.png")
        hide_left_sidebar(driver)
        before = wait_for(lambda: (p := _page(driver)) and p["state"] == "ready" and p["frame"] and p,
                          timeout=PAGE_TIMEOUT, what="the timeline's frame and a ready 3D view")
        assert before["canvas"] == 1 and before["step"] == "0"
        box = driver.find_element(By.CSS_SELECTOR, TIMELINE)
        driver.execute_script("arguments[0].scrollIntoView({block: 'start'});", box)

        handle = box.find_element(By.CSS_SELECTOR, ".widget-slider .noUi-handle")
        ActionChains(driver).drag_and_drop_by_offset(handle, 260, 0).perform()
        moved = wait_for(lambda: (p := _page(driver)) and p["frame"] != before["frame"] and p["step"] not in ("", "0")
                         and p["readout"] != before["readout"] and p,
                         timeout=PAGE_TIMEOUT, what="the frame, readout and 3D pose to follow the slider")
        timeline_shot = save_png(box.screenshot_as_png, artifacts / "pick-timeline.png")

        canvas = box.find_element(By.CSS_SELECTOR, ".grasplab-view3d canvas")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", canvas)
        still = canvas.screenshot_as_png
        ActionChains(driver).move_to_element(canvas).click_and_hold().move_by_offset(140, 40).release().perform()
        orbited = wait_for(lambda: (p := _page(driver)) and abs(p["azimuth"] - moved["azimuth"]) > 5 and p["sent"]
                           and p, timeout=PAGE_TIMEOUT, what="the 3D view to orbit under the drag and send its camera")
        assert canvas.screenshot_as_png != still, "the 3D view should look different from the new angle"
        view_shot = save_png(canvas.screenshot_as_png, artifacts / "pick-3d-view.png")

        sent = wait_for(lambda: (folder / "camera.json").is_file() and json.loads((folder / "camera.json").read_text()),
                        timeout=PAGE_TIMEOUT, what="the kernel to receive the camera after the drag")
        assert abs(sent["azimuth"] - orbited["azimuth"]) < 0.2
        assert _off_server(driver, lab.port) == []
        assert "grip force" in moved["readout"] and "object height" in moved["readout"]
    _keep(timeline_shot, "pick-timeline.png")
    _keep(view_shot, "pick-3d-view.png")
