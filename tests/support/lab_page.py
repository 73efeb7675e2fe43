"""Driving a notebook in JupyterLab 4 the way a student does: menus, prompts and outputs.

Every wait is on page state (cell prompts, the document's dirty mark, and JupyterLab's own
state of the notebook: its session's kernel, the current widget, whether a command is enabled),
never a fixed sleep. Cells are found by their position, which matches the notebook file because
the tests turn JupyterLab's cell windowing off.

A command is sent only once the page can carry it out. JupyterLab drops a run command without a
word in two states that the page does not show: a code cell whose session has no kernel yet is
skipped (its prompt cleared, nothing sent), and a menu item whose command is disabled (a notebook
command is enabled only while the notebook is the shell's current widget) does nothing when
clicked. The toolbar's execution indicator is no guide: it says ``idle`` before any kernel has
been asked for. So the helpers read the session from ``window.jupyterapp`` (the test servers
expose it) and count the execute requests the notebook's kernel connection sends.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from urllib.parse import unquote, urlparse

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


# JupyterLab's state of the shell's current widget, when it is a notebook: its file, whether the file is
# loaded and every cell is a widget, its session's kernel (status and connection), the active cell, whether
# each command of arguments[0] is enabled, and how many execute requests its kernel connection has sent
# since _COUNT_EXECUTES_JS began to count them.
_NOTEBOOK_JS = """
const app = window.jupyterapp;
if (!app) return {app: false};
const panel = app.shell.currentWidget;
if (!panel || !panel.content || !panel.sessionContext || !panel.context)
  return {app: true, current: panel ? panel.title.label : null};
const session = panel.sessionContext, kernel = session.session ? session.session.kernel : null;
return {
  app: true, current: panel.context.path, loaded: panel.context.isReady,
  cells: panel.content.model ? panel.content.model.cells.length : 0, widgets: panel.content.widgets.length,
  session: session.isReady, kernel: kernel ? kernel.status : null,
  connection: kernel ? kernel.connectionStatus : null, pending_input: session.pendingInput,
  active: panel.content.activeCellIndex,
  enabled: Object.fromEntries(arguments[0].map(c => [c, app.commands.isEnabled(c)])),
  sent: kernel && kernel.__sentExecutes !== undefined ? kernel.__sentExecutes : null,
};
"""
_COUNT_EXECUTES_JS = """
const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
if (kernel.__sentExecutes === undefined) {
  kernel.__sentExecutes = 0;
  kernel.anyMessage.connect((_, m) => {
    if (m.direction === 'send' && m.msg.header.msg_type === 'execute_request') kernel.__sentExecutes += 1;
  });
}
return kernel.__sentExecutes;
"""
# s for the page to answer one action (a menu to open, a clicked run command to send its first cell, which
# JupyterLab does at once): a bound for a page too loaded to answer, not a speed
PAGE_TIMEOUT = 300.0


def notebook_state(driver: WebDriver, *commands: str) -> dict:
    """JupyterLab's own state of the current notebook (see ``_NOTEBOOK_JS``), with ``commands`` checked."""
    return driver.execute_script(_NOTEBOOK_JS, list(commands))


def kernel_ready(state: dict, path: str | None = None) -> bool:
    """Is the notebook (at ``path``, if given) current, loaded, every cell a widget, and its kernel connected
    and idle, with no prompt for input?"""
    return bool(state.get("current") is not None and (path is None or state["current"] == path)
                and state.get("loaded") and state.get("session") and state["cells"] == state["widgets"]
                and state["connection"] == "connected" and state["kernel"] == "idle" and not state["pending_input"])


def kernel_status(driver: WebDriver) -> str:
    """The current notebook's kernel status as its session holds it: 'idle', 'busy', ...; '' when it has none."""
    state = notebook_state(driver)
    if state.get("connection") not in (None, "connected"):
        return state["connection"]
    return state.get("kernel") or ""


def open_notebook(driver: WebDriver, url: str, n_cells: int, *, timeout: float = PAGE_TIMEOUT) -> None:
    """Load ``url`` (a /lab/tree/... address) and wait until the notebook is the current widget with all
    ``n_cells`` cells on the page and its kernel connected and idle."""
    path = unquote(urlparse(url).path.split("/lab/tree/", 1)[1])
    driver.get(url)
    wait_for(lambda: len(cells(driver)) == n_cells and kernel_ready(state := notebook_state(driver), path)
             and state["cells"] == n_cells, timeout=timeout,
             what=f"{path} to show its {n_cells} cells, current, with its kernel connected and idle",
             detail=lambda: f"{len(cells(driver))} cells on the page, JupyterLab's state {notebook_state(driver)}")


def menu_command(driver: WebDriver, menu: str, command: str, *, timeout: float = PAGE_TIMEOUT) -> None:
    """Open the menu bar's ``menu`` (e.g. 'Run') and click its item for ``command`` once the item is enabled.

    A disabled item swallows the click (JupyterLab only logs "Command ... is disabled" to the console).
    """
    def menu_item():
        for item in driver.find_elements(By.CSS_SELECTOR, ".lm-MenuBar-item"):
            if item.text.strip() == menu:
                return item
        return None

    wait_for(menu_item, timeout=timeout, what=f"the {menu!r} menu").click()
    selector = f".lm-Menu li.lm-Menu-item[data-command='{command}']"

    def enabled_item():
        shown = [e for e in driver.find_elements(By.CSS_SELECTOR, selector) if e.is_displayed()]
        return [e for e in shown if "lm-mod-disabled" not in (e.get_attribute("class") or "")]

    wait_for(enabled_item, timeout=timeout, what=f"the {command!r} item of the {menu!r} menu, enabled",
             detail=lambda: f"JupyterLab's state {notebook_state(driver, command)}")[0].click()


def select_cell(driver: WebDriver, index: int) -> None:
    """Make cell ``index`` the active cell by clicking its prompt (command mode, no editing)."""
    cell = driver.find_elements(By.CSS_SELECTOR, CELLS)[index]
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", cell)
    cell.find_element(By.CSS_SELECTOR, ".jp-InputArea-prompt").click()
    wait_for(lambda: "jp-mod-active" in (cell.get_attribute("class") or "")
             and notebook_state(driver).get("active") == index, timeout=PAGE_TIMEOUT,
             what=f"cell {index} to become active", detail=lambda: f"JupyterLab's state {notebook_state(driver)}")


def _unrun(state: list[CellState], before: int) -> str:
    """The code cells of ``state`` that have not run since execution count ``before``, with their prompts."""
    left = [f"{i} {c.prompt}" for i, c in enumerate(state) if c.code and (c.count or 0) <= before]
    return ", ".join(left) if left else "none"


def run_and_wait(driver: WebDriver, menu: str, command: str, *, timeout: float) -> list[CellState]:
    """Run ``command`` from ``menu`` and wait until the run is over; return the cells' state then.

    The command is clicked once, when JupyterLab can run it: the notebook current, its kernel
    connected and idle, the command enabled. It must then send a cell to the kernel. JupyterLab
    sends the cells one at a time and stops at the first that raises, leaving the rest unrun, as
    a student sees it. The run is over when nothing runs, the kernel is idle, and the last cell
    that ran in it is either the notebook's last code cell or one that raised; the page must show
    that twice in a row, a poll apart.
    """
    wait_for(lambda: kernel_ready(state := notebook_state(driver, command)) and state["enabled"][command],
             timeout=PAGE_TIMEOUT, what=f"the notebook's kernel to be idle and {command!r} enabled",
             detail=lambda: f"JupyterLab's state {notebook_state(driver, command)}")
    start = cells(driver)
    before = max((c.count or 0) for c in start)
    last_code = max(i for i, c in enumerate(start) if c.code)
    sent_before = driver.execute_script(_COUNT_EXECUTES_JS)
    menu_command(driver, menu, command)
    wait_for(lambda: (notebook_state(driver).get("sent") or 0) > sent_before, timeout=PAGE_TIMEOUT,
             what=f"{command!r} to send a cell to the kernel",
             detail=lambda: f"JupyterLab's state {notebook_state(driver, command)}, console "
                            f"{[e['message'] for e in driver.get_log('browser')][-5:]}")
    seen: list[list[str]] = []

    def over() -> list[CellState] | None:
        now = cells(driver)
        ran = [i for i, c in enumerate(now) if c.code and (c.count or 0) > before]
        done = (bool(ran) and not any(c.running for c in now) and kernel_status(driver) == "idle"
                and (ran[-1] == last_code or now[ran[-1]].raised))
        prompts = [c.prompt for c in now]
        steady = done and seen == [prompts]
        seen[:] = [prompts] if done else []
        return now if steady else None

    def progress() -> str:
        state = notebook_state(driver)
        return (f"code cells not run: {_unrun(cells(driver), before)}; kernel {state.get('kernel')} "
                f"({state.get('connection')}), {(state.get('sent') or 0) - sent_before} execute requests sent")

    return wait_for(over, timeout=timeout, what=f"{command} to finish and the kernel to be idle", poll=1.0,
                    detail=progress)


def save(driver: WebDriver, *, timeout: float = PAGE_TIMEOUT) -> None:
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
    wait_for(lambda: not driver.find_elements(By.CSS_SELECTOR, tab), timeout=PAGE_TIMEOUT,
             what="the left sidebar to close")
