"""The one way a record leaves the sandbox: a unix socket, read by the grader while the graded cell runs.

A graded call records in a forked child of the kernel (see :mod:`autograder.core.kernel`), which
stops every other process of the sandbox before it connects. The grader accepts a record only

- while a cell of that record's run executes (the *window* the runner opens at the cell's start
  and closes when the cell ends),
- from a process of this sandbox that has one thread and is, at that moment, the only one awake
  in it (every thread of every other process stopped or gone),
- once per run: the first record accepted seals the run, and nothing later replaces it;
- only up to the run's byte budget (``max_bytes``): a larger record is refused from its length alone,
  before any of it is read, so the outcome does not depend on how fast it could be read; that refusal
  seals the run too, so whatever the sender does next, the run's outcome is the refusal.

Whether a record came in its cell's window is decided when its sender connects, and closing the
window waits for a record being read: a record that is slow to read is judged as it arrived.

A thread, an IPython hook or a process of an earlier cell that writes a record while the kernel
is awake is therefore refused; nothing is read from a file.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import threading
from pathlib import Path

from autograder.core.kernel import stopped

MAX_RECORD_BYTES = 64 * 2**20
READ_TIMEOUT_S = 60.0
CLOSE_WAIT_S = 5.0  # how long closing a window waits for a record being read (a budget's record reads in under 1 s)


def _stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of ``pid``, or None if it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return fields[0], int(fields[1])
    except (OSError, IndexError, ValueError):
        return None


def descendants(root: int) -> set[int]:
    """Every living process below ``root`` (not ``root`` itself)."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            info = _stat(int(entry))
            if info is not None:
                parents[int(entry)] = info[1]
    family: set[int] = set()
    frontier = {root}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - family
        family |= frontier
    return family


def _peer_pid(conn: socket.socket) -> int:
    return struct.unpack("3i", conn.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, struct.calcsize("3i")))[0]


def _read_exact(conn: socket.socket, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = conn.recv(min(n - got, 2**20))
        if not chunk:
            raise ConnectionError("the record was cut short")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


class Channel:
    """The listening socket of one sandbox run, and the records it accepted.

    Args:
        path: where the socket is made (a folder the sandbox sees, read-only).
        sandboxed: whether the kernel runs in bubblewrap (whose own two processes are not the student's).
        max_bytes: the largest record accepted; a larger one is refused unread, and :attr:`oversized` says why
            for each run whose window was open.

    Use :meth:`attach` once the kernel has started, :meth:`open` and :meth:`close` around each graded
    cell, and read :attr:`sealed` (run -> evidence).
    """

    def __init__(self, path: Path, *, sandboxed: bool, max_bytes: int = MAX_RECORD_BYTES) -> None:
        self.path, self.sandboxed, self.max_bytes = path, sandboxed, min(max_bytes, MAX_RECORD_BYTES)
        self.sealed: dict[str, dict] = {}
        self.refused: list[str] = []  # why records were refused, for debugging the course
        self.oversized: dict[str, str] = {}  # run -> why its record was refused for its size (the student sees it)
        self._reading = threading.Condition()
        self._in_flight = False  # a record that came within a window is being read
        self._root: int | None = None
        self._window: frozenset[str] = frozenset()
        self._lock = threading.Lock()
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.bind(str(path))
        os.chmod(path, 0o777)  # the sandbox's user connects
        self._sock.listen(8)
        self._sock.settimeout(0.2)
        self._running = True
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def __enter__(self) -> Channel:
        return self

    def __exit__(self, *exc) -> None:
        self._running = False
        self._thread.join(5)
        self._sock.close()

    def attach(self, root_pid: int) -> None:
        """The host pid of the process the kernel was started as (bubblewrap's, or the kernel's own)."""
        self._root = root_pid

    def open(self, runs: set[str]) -> None:
        """Accept records of ``runs`` (not yet sealed) until :meth:`close`."""
        with self._lock:
            self._window = frozenset(runs)

    def close(self) -> None:
        """Accept no record until the next :meth:`open`, once a record that came in the window is read."""
        with self._reading:
            self._reading.wait_for(lambda: not self._in_flight, timeout=CLOSE_WAIT_S)
        with self._lock:
            self._window = frozenset()

    def _sandbox(self) -> set[int]:
        """The processes of the sandbox that run student code."""
        if self._root is None:
            return set()
        below = descendants(self._root)
        if not self.sandboxed:
            return below | {self._root}  # the root is the kernel itself
        # bubblewrap's process and its init (the root's children that are bubblewrap) run no student code.
        inits = {p for p in below if _stat(p) and _stat(p)[1] == self._root and _is_bwrap(p)}
        return below - inits

    def _authentic(self, peer: int) -> str:
        """'' if ``peer`` may hand in a record now, else why not."""
        processes = self._sandbox()
        if peer not in processes:
            return f"process {peer} is not one of the sandbox's"
        if _threads(peer) != 1:
            return f"process {peer} has other threads"
        awake = [p for p in processes - {peer} if not stopped(p)]
        return f"processes {sorted(awake)} were awake" if awake else ""

    def _serve(self) -> None:
        while self._running:
            try:
                conn, _ = self._sock.accept()
            except OSError:
                continue
            with conn:
                try:
                    self._receive(conn)
                except (OSError, ConnectionError, ValueError, RecursionError) as exc:
                    self.refused.append(f"{type(exc).__name__}: {exc}")
                finally:
                    with self._reading:
                        self._in_flight = False
                        self._reading.notify_all()

    def _receive(self, conn: socket.socket) -> None:
        conn.settimeout(READ_TIMEOUT_S)
        peer = _peer_pid(conn)
        why = self._authentic(peer)  # before reading: the sender must be alone awake when it connects
        if why:  # nothing of it is read, so a flood of refused records costs the grader no time
            self.refused.append(why)
            self.wake()
            conn.sendall(b"no")
            return
        with self._lock, self._reading:
            window = self._window  # as the sender connected: reading it may outlast the cell's window
            self._in_flight = True
        (size,) = struct.unpack("!Q", _read_exact(conn, 8))
        if size > self.max_bytes:
            why = (f"its record was {size / 2**20:.1f} MiB, over the {self.max_bytes / 2**20:.1f} MiB that one "
                   "graded cell may send, so it was refused before any of it was read or replayed; an honest answer "
                   "sends a small part of that. Look for a loop that steps the simulation without end")
            with self._lock:
                for name in window - set(self.sealed):
                    self.oversized.setdefault(name, why)
            self.refused.append(f"a record of {size} bytes is over the limit of {self.max_bytes}")
            self.wake()
            conn.sendall(b"no")
            return
        frame = json.loads(_read_exact(conn, size).decode("utf-8"))
        why = self._authentic(peer)
        if isinstance(frame, dict) and "error" in frame and "run" not in frame:
            why = f"the recorder failed: {str(frame['error'])[:500]}"
        run = frame.get("run") if isinstance(frame, dict) else None
        evidence = frame.get("evidence") if isinstance(frame, dict) else None
        with self._lock:
            if not why and run not in window:
                why = f"no cell of run {run!r} was running"
            if not why and run in self.sealed:
                why = f"run {run!r} was sealed already"
            if not why and run in self.oversized:
                why = f"run {run!r} was sealed by a refused record of its own (over the size limit)"
            if not why and not isinstance(evidence, dict):
                why = "the record holds no evidence"
            if why:
                self.refused.append(why)
                self.wake()  # before the answer: the sender waits for it, so nothing else runs meanwhile
                conn.sendall(b"no")
                return
            self.sealed[run] = evidence
        conn.sendall(b"ok")  # the sender wakes the others (waking them here would race with its next record)

    def wake(self) -> None:
        """SIGCONT every process of the sandbox (after a refused record, whose sender may not wake them)."""
        for pid in self._sandbox():
            try:
                os.kill(pid, signal.SIGCONT)
            except OSError:
                pass


def _threads(pid: int) -> int:
    try:
        return len(os.listdir(f"/proc/{pid}/task"))
    except OSError:
        return 0


def _is_bwrap(pid: int) -> bool:
    try:
        return Path(os.readlink(f"/proc/{pid}/exe")).name == "bwrap"
    except OSError:
        return False
