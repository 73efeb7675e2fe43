"""Driving a notebook in JupyterLab 4 the way a student does: menus, prompts and outputs.

Every wait is on page state (cell prompts, the kernel's execution indicator, the document's
dirty mark), never a fixed sleep. Cells are found by their position, which matches the
notebook file because the tests turn JupyterLab's cell windowing off.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

from selenium.webdriver.common.by import By
from selenium.webdriver.remote.webdriver import WebDriver

from browser_support import wait_for

CELLS = ".jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook .jp-Cell"
PROMPT = re.compile(r"^\[(\d+| |\*)\]:$")
EXCEPTION_LINE = re.compile(r"^[A-Za-z_][\w.]*(Error|Exception|Exit|Interrupt)\b")  # a traceback's last line

# One round trip returns the state of every cell, so that a wait sees a consistent page.
_CELL_STATE_JS = """
const cells = Array.from(document.querySelectorAll(arguments[0]));
return cells.map(cell => {
  const prompt = cell.querySelector('.jp-InputArea-prompt');
  const outputs = Array.from(cell.querySelectorAll('.jp-OutputArea-output'));
  return {
    code: cell.classList.contains('jp-CodeCell'),
    prompt: prompt ? prompt.textContent.trim() : '',
    images: cell.querySelectorAll('.jp-OutputArea-output img').length,
    errors: outputs.filter(o => o.getAttribute('data-mime-type') === 'application/vnd.jupyter.stderr')
                   .map(o => o.innerText),
    text: outputs.map(o => o.innerText).join('\\n'),
  };
});
"""


@dataclass(frozen=True)
class CellState:
    """What the page shows of one cell: its prompt (``[3]:``, ``[*]:`` or ``[ ]:``) and outputs.

    ``errors`` holds the visible text of outputs JupyterLab renders as errors (tracebacks and
    stderr share that look); ``text`` all of its output text; ``images`` its <img> outputs.
    """

    code: bool
    prompt: str
    images: int
    errors: tuple[str, ...]
    text: str

    @property
    def count(self) -> int | None:
        """The execution count, or None for a cell that has not run (or is running)."""
        match = PROMPT.match(self.prompt)
        return int(match.group(1)) if match and match.group(1).isdigit() else None

    @property
    def running(self) -> bool:
        return self.prompt == "[*]:"

    @property
    def raised(self) -> bool:
        """Does the cell show an exception (not just a warning on stderr)?"""
        return any(EXCEPTION_LINE.match(line.strip()) for text in self.errors for line in text.splitlines())


def cells(driver: WebDriver) -> list[CellState]:
    """The state of every cell of the open notebook, in order."""
    raw = driver.execute_script(_CELL_STATE_JS, CELLS)
    return [CellState(c["code"], c["prompt"], c["images"], tuple(c["errors"]), c["text"]) for c in raw]


def kernel_status(driver: WebDriver) -> str:
    """The open notebook's kernel status from its toolbar indicator: 'idle', 'busy', 'starting', ..."""
    indicators = driver.find_elements(By.CSS_SELECTOR, ".jp-NotebookPanel:not(.lm-mod-hidden) "
                                                       ".jp-Notebook-ExecutionIndicator")
    return indicators[0].get_attribute("data-status") if indicators else ""


def open_notebook(driver: WebDriver, url: str, n_cells: int, *, timeout: float = 180.0) -> None:
    """Load ``url`` (a /lab/tree/... address) and wait until all ``n_cells`` cells show and the kernel is idle."""
    driver.get(url)
    wait_for(lambda: len(cells(driver)) == n_cells, timeout=timeout, what=f"the notebook's {n_cells} cells")
    wait_for(lambda: kernel_status(driver) == "idle", timeout=timeout, what="the kernel to start and be idle")


def menu_command(driver: WebDriver, menu: str, command: str, *, timeout: float = 30.0) -> None:
    """Open the menu bar's ``menu`` (e.g. 'Run') and click its item for the ``command`` id."""
    def menu_item():
        for item in driver.find_elements(By.CSS_SELECTOR, ".lm-MenuBar-item"):
            if item.text.strip() == menu:
                return item
        return None

    wait_for(menu_item, timeout=timeout, what=f"the {menu!r} menu").click()
    selector = f".lm-Menu li.lm-Menu-item[data-command='{command}']"
    wait_for(lambda: [e for e in driver.find_elements(By.CSS_SELECTOR, selector) if e.is_displayed()],
             timeout=timeout, what=f"the {command!r} item of the {menu!r} menu")[0].click()


def select_cell(driver: WebDriver, index: int) -> None:
    """Make cell ``index`` the active cell by clicking its prompt (command mode, no editing)."""
    cell = driver.find_elements(By.CSS_SELECTOR, CELLS)[index]
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", cell)
    cell.find_element(By.CSS_SELECTOR, ".jp-InputArea-prompt").click()
    wait_for(lambda: "jp-mod-active" in (cell.get_attribute("class") or ""), timeout=10,
             what=f"cell {index} to become active")


# s after a run command with no cell run, running or queued, before the command is sent once more
RESEND_S = 60.0


def run_and_wait(driver: WebDriver, menu: str, command: str, *, timeout: float) -> list[CellState]:
    """Run ``command`` from ``menu`` and wait until the run is over; return the cells' state then.

    JupyterLab sends the cells one at a time and stops at the first that raises, leaving the
    rest unrun, as a student sees it. The run is over when nothing runs, the kernel is idle,
    and the last cell that ran in it is either the notebook's last code cell or one that
    raised; the page must show that twice in a row, a poll apart.
    """
    start = cells(driver)
    before = max((c.count or 0) for c in start)
    last_code = max(i for i, c in enumerate(start) if c.code)
    menu_command(driver, menu, command)
    sent = [time.monotonic()]
    seen: list[list[str]] = []

    def over() -> list[CellState] | None:
        now = cells(driver)
        ran = [i for i, c in enumerate(now) if c.code and (c.count or 0) > before]
        if not ran and not any(c.running for c in now) and len(sent) == 1 and time.monotonic() - sent[0] > RESEND_S:
            # nothing ran, runs or waits to run: the menu did not take the click (seen on a loaded machine); the
            # command is sent once more, as a student would click again
            menu_command(driver, menu, command)
            sent.append(time.monotonic())
        done = (bool(ran) and not any(c.running for c in now) and kernel_status(driver) == "idle"
                and (ran[-1] == last_code or now[ran[-1]].raised))
        prompts = [c.prompt for c in now]
        steady = done and seen == [prompts]
        seen[:] = [prompts] if done else []
        return now if steady else None

    return wait_for(over, timeout=timeout, what=f"{command} to finish and the kernel to be idle", poll=1.0)


def save(driver: WebDriver, *, timeout: float = 60.0) -> None:
    """File → Save Notebook, then wait until the document no longer shows unsaved changes."""
    menu_command(driver, "File", "docmanager:save")
    dirty = ".lm-TabBar-tab.jp-mod-current.jp-mod-dirty"
    wait_for(lambda: not driver.find_elements(By.CSS_SELECTOR, dirty), timeout=timeout,
             what="the notebook to be saved")


def scroll_to(driver: WebDriver, index: int, *, outputs: bool = False) -> None:
    """Scroll cell ``index`` (or, with ``outputs``, its outputs) to the top of the notebook's view."""
    target = driver.find_elements(By.CSS_SELECTOR, CELLS)[index]
    if outputs:
        target = target.find_element(By.CSS_SELECTOR, ".jp-Cell-outputWrapper")
    driver.execute_script("arguments[0].scrollIntoView({block: 'start'});", target)


def hide_left_sidebar(driver: WebDriver) -> None:
    """Collapse the file browser (click its open tab) to leave the width to the notebook."""
    tab = ".jp-SideBar.jp-mod-left .lm-TabBar-tab.lm-mod-current"
    for element in driver.find_elements(By.CSS_SELECTOR, tab):
        element.click()
    wait_for(lambda: not driver.find_elements(By.CSS_SELECTOR, tab), timeout=10, what="the left sidebar to close")
