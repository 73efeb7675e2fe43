"""A JupyterLab server and a headless Chromium for the browser tests, both always torn down.

Chromium and its driver come from Debian (``scripts/setup.sh`` installs ``chromium`` and
``chromium-driver``); nothing is downloaded at run time. Selenium is told both paths, so it
never looks for a browser of its own.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
)
# JupyterLab user settings of the tests: every cell stays in the page (no windowing, so that all
# outputs can be counted), and no news or update checks reach out to the network.
LAB_SETTINGS = {
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {"fetchNews": "false",
                                                                         "checkForUpdates": False},
}

T = TypeVar("T")


class BrowserMissing(RuntimeError):
    """Debian's Chromium or its driver is not installed."""


class Timeout(AssertionError):
    """A page or server never reached the state a test waited for."""


def require_chromium() -> None:
    """Raise :class:`BrowserMissing`, naming the fix, unless Chromium, its driver and Selenium are here."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.is_file()]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("the Python package selenium")
    if missing:
        raise BrowserMissing(f"the browser tests need {', '.join(missing)}: run scripts/setup.sh "
                             "(Debian chromium and chromium-driver, then environment.txt)")


@pytest.fixture(scope="module", autouse=True)
def chromium_installed() -> None:
    """Fail (never skip) every browser test of a module at once when Chromium is missing.

    A browser test module takes it with ``from browser_support import chromium_installed``.
    """
    try:
        require_chromium()
    except BrowserMissing as exc:
        pytest.fail(str(exc), pytrace=False)



def wait_for(condition: Callable[[], T | None], *, timeout: float, what: str, poll: float = 0.25,
             detail: Callable[[], str] | None = None) -> T:
    """Poll ``condition`` until it returns something truthy and return that; raise :class:`Timeout` naming ``what``
    (and, with ``detail``, what it returns then: the state that was found instead)."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise Timeout(f"waited {timeout:g} s for {what}" + (f"; found {detail()}" if detail else ""))
        time.sleep(poll)


def free_port() -> int:
    """A TCP port on localhost that nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def descendants(pid: int) -> list[int]:
    """Every live process below ``pid`` (children first), read from /proc."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        parents.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _kill(pids: list[int]) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def stop_process(proc: subprocess.Popen, *, grace: float = 20.0) -> None:
    """SIGTERM ``proc``, wait ``grace`` seconds, then SIGKILL it and whatever it left behind."""
    family = descendants(proc.pid)
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
    _kill([pid for pid in family if Path(f"/proc/{pid}").exists()])


@dataclass
class JupyterLab:
    """A running ``jupyter lab`` on localhost, serving ``root``; ``url(path)`` carries the token."""

    root: Path
    port: int
    token: str
    proc: subprocess.Popen
    log: Path

    def address(self, path: str = "lab") -> str:
        """The page's address without the token, for a browser that has logged in."""
        return f"http://127.0.0.1:{self.port}/{path.lstrip('/')}"

    def url(self, path: str = "lab") -> str:
        """The page's address with the token, which logs a browser in for that path."""
        sep = "&" if "?" in path else "?"
        return f"{self.address(path)}{sep}token={self.token}"

    def log_in(self, driver) -> None:
        """Open JupyterLab with the token so that ``driver`` holds a login cookie valid for every page.

        (A token on a deeper page sets a cookie for that path only, and formgrader's API calls
        would then be sent to the login page.)
        """
        driver.get(self.url("lab"))
        wait_for(lambda: [c for c in driver.get_cookies() if c["name"].startswith("username-") and c["path"] == "/"],
                 timeout=300, what="JupyterLab's login cookie")

    def api(self, path: str) -> dict | list:
        """GET a JSON endpoint of the server, e.g. ``api/kernels``."""
        with urllib.request.urlopen(self.url(path), timeout=10) as response:
            return json.load(response)

    def log_text(self) -> str:
        return self.log.read_text(encoding="utf-8", errors="replace")


def _write_settings(settings_dir: Path) -> None:
    for name, values in LAB_SETTINGS.items():
        path = settings_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values), encoding="utf-8")


def _answers(lab: JupyterLab) -> bool:
    if lab.proc.poll() is not None:
        raise RuntimeError(f"jupyter lab exited {lab.proc.returncode}:\n{lab.log_text()[-3000:]}")
    try:
        lab.api("api/status")
    except (urllib.error.URLError, ConnectionError, TimeoutError):
        return False
    return True


@contextlib.contextmanager
def jupyter_lab(root: Path, state: Path, *, cwd: Path | None = None, env: dict[str, str] | None = None,
                drop_env: tuple[str, ...] = (), timeout: float = 300.0) -> Iterator[JupyterLab]:
    """Run JupyterLab 4 on a free localhost port with a fresh token, serving ``root``.

    ``state`` receives the server's private config, runtime and settings folders and its log.
    The server's kernels inherit its environment: ``os.environ`` with ``MUJOCO_GL=osmesa``,
    plus ``env``, minus ``drop_env``. ``cwd`` is where the server starts (nbgrader's formgrader
    reads ``nbgrader_config.py`` from there). On exit the server, its kernels and anything else
    it started are stopped.
    """
    state.mkdir(parents=True, exist_ok=True)
    for sub in ("config", "runtime", "settings", "workspaces"):
        (state / sub).mkdir(exist_ok=True)
    _write_settings(state / "settings")
    server_env = dict(os.environ, MUJOCO_GL="osmesa", JUPYTER_CONFIG_DIR=str(state / "config"),
                      JUPYTER_RUNTIME_DIR=str(state / "runtime"), JUPYTERLAB_SETTINGS_DIR=str(state / "settings"),
                      JUPYTERLAB_WORKSPACES_DIR=str(state / "workspaces"), **(env or {}))
    for name in drop_env:
        server_env.pop(name, None)
    port, token = free_port(), secrets.token_hex(16)
    log = state / "jupyterlab.log"
    argv = [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ServerApp.ip=127.0.0.1",
            f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
            f"--ServerApp.root_dir={root}", "--ServerApp.open_browser=False", "--LabApp.news_url=",
            "--ServerApp.shutdown_no_activity_timeout=1800", "--MappingKernelManager.cull_idle_timeout=0",
            "--LabApp.expose_app_in_browser=True"]  # window.jupyterapp: lab_page reads the session's own state
    if os.geteuid() == 0:
        argv.append("--ServerApp.allow_root=True")  # CI containers run as root
    with log.open("w", encoding="utf-8") as sink:
        proc = subprocess.Popen(argv, cwd=cwd or root, env=server_env, stdout=sink, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    lab = JupyterLab(root=root, port=port, token=token, proc=proc, log=log)
    try:
        wait_for(lambda: _answers(lab), timeout=timeout, what=f"jupyter lab to answer on port {port}")
        yield lab
    finally:
        stop_process(proc)


@contextlib.contextmanager
def chromium(profile: Path, *, width: int = 1280, height: int = 1000) -> Iterator:
    """A headless Debian Chromium under Selenium, with a fresh profile in ``profile``; always quit."""
    require_chromium()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    if profile.exists():
        shutil.rmtree(profile)
    profile.mkdir(parents=True)
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})  # console.log too, for failure messages
    service = Service(executable_path=str(CHROMEDRIVER), log_output=str(profile.parent / f"{profile.name}.log"))
    driver = webdriver.Chrome(service=service, options=options)
    driver_pid = service.process.pid
    try:
        yield driver
    finally:
        family = descendants(driver_pid)
        with contextlib.suppress(Exception):
            driver.quit()
        _kill([pid for pid in family if Path(f"/proc/{pid}").exists()])


def save_png(png: bytes, path: Path, *, colors: int = 256) -> Path:
    """Write a screenshot to ``path`` as an optimised palette PNG (a fraction of the raw size)."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    image = Image.open(io.BytesIO(png)).convert("RGB")
    image.quantize(colors=colors, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    return path
