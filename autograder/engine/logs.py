"""Where the grader's diagnostics go: the ``autograder`` logger tree, and its one handler per front end.

Every module logs through ``log = logging.getLogger(__name__)``; nothing here decides what a
module says. The front end decides where it goes, once:

- ``python -m autograder`` calls :func:`configure` with its ``--log-level``: records at that level
  and above go to stderr, each as one line the way the command has always written it (an error as
  ``error: ...``, a warning as ``WARNING: ...``, news as it is, a debugging detail as
  ``debug: [module] ...``). The workers of a local pool start with :func:`inherit`, at the level
  of the process that made the pool.
- ``nbgrader autograde`` grades inside :func:`to_logger` of its application's logger, so that
  nbgrader's own handlers (and so its ``--log-level`` and ``--logfile``) decide what is shown.
- A service that grades in its own process configures the ``autograder`` logger as it likes and
  calls neither.

What a command answers (the table of grades, the paths it wrote, the progress bar) is printed,
not logged: it is the command's output, at every level.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Iterator

ROOT = "autograder"
LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL")
PREFIXES = {logging.DEBUG: "debug: [{name}] ", logging.INFO: "", logging.WARNING: "WARNING: ",
            logging.ERROR: "error: ", logging.CRITICAL: "error: "}


class _LineFormatter(logging.Formatter):
    """A record as the command line shows it: its level's prefix (:data:`PREFIXES`), then the message."""

    def format(self, record: logging.LogRecord) -> str:
        prefix = PREFIXES.get(record.levelno, f"{record.levelname.lower()}: ")
        return prefix.format(name=record.name) + super().format(record)


class _Stderr(logging.StreamHandler):
    """A handler that writes to whatever ``sys.stderr`` is when a record comes (as logging's last resort does)."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, _value) -> None:
        pass


def configure(level: str | int = "INFO") -> logging.Logger:
    """Show the ``autograder`` logger's records at ``level`` (a name of :data:`LEVELS`, or a number) and above on
    stderr, one line each; a handler an earlier call made is replaced, so calling it twice logs once."""
    logger = logging.getLogger(ROOT)
    for old in [h for h in logger.handlers if isinstance(h, _Stderr)]:
        logger.removeHandler(old)
    handler = _Stderr()
    handler.setFormatter(_LineFormatter())
    logger.addHandler(handler)
    logger.setLevel(level.upper() if isinstance(level, str) else level)
    logger.propagate = False  # the command line's stderr is this handler's alone: no record twice
    return logger


def current_level() -> int:
    """The level the ``autograder`` logger shows records at, for a worker process to start with (:func:`inherit`)."""
    return logging.getLogger(ROOT).getEffectiveLevel()


def inherit(level: int) -> None:
    """The initializer of a pool's worker process: log as its parent does, at ``level``, on the stderr they share."""
    configure(level)


class _Forward(logging.Handler):
    """Hands each record to another logger's handlers, which decide by their own levels whether to show it."""

    def __init__(self, target: logging.Logger) -> None:
        super().__init__()
        self.target = target

    def emit(self, record: logging.LogRecord) -> None:
        if self.target.isEnabledFor(record.levelno):
            self.target.handle(record)


def _lowest_shown(target: logging.Logger) -> int:
    """The lowest level any handler of ``target`` shows (at least 1: level 0 would defer to the root logger)."""
    handlers = target.handlers or [logging.Handler()]
    return max(1, target.getEffectiveLevel(), min(h.level for h in handlers))


@contextlib.contextmanager
def to_logger(target: logging.Logger | logging.LoggerAdapter) -> Iterator[None]:
    """Within the block, the ``autograder`` logger's records go to ``target`` (such as nbgrader's application
    logger, or the logger of an adapter) instead of on to the root logger, from the lowest level a handler of
    ``target`` shows; the logger is as it was after the block."""
    if isinstance(target, logging.LoggerAdapter):
        target = target.logger
    logger = logging.getLogger(ROOT)
    saved = logger.level, logger.propagate
    forward = _Forward(target)
    logger.addHandler(forward)
    logger.setLevel(_lowest_shown(target))
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(forward)
        logger.setLevel(saved[0])
        logger.propagate = saved[1]
