"""The student's kernel in a box: bubblewrap namespaces plus resource limits.

The kernel sees a read-only system (``/usr``, ``/etc``, the Python installation and the
``grasplab`` library), a private ``/tmp``, no network, and writes only to its own scratch
folder. It does not see the instructor notebooks, ``autograder/``, other submissions, the
gradebook or the course secret. rlimits cap its address space, file size and CPU time; a cgroup
(where this machine lets us make one) caps its processes, because root is exempt from the
process rlimit.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import grasplab
from grasplab.scene import scene_path

PIDS_CGROUP = Path("/sys/fs/cgroup/pids")
MEMORY_CGROUP = Path("/sys/fs/cgroup/memory")


@dataclass(frozen=True)
class Limits:
    """Resource limits of one student kernel.

    Attributes:
        memory_bytes: address space of each process.
        processes: processes and threads of the whole sandbox.
        file_bytes: largest file the kernel may write.
        cpu_s: CPU seconds of each process.
        wall_s: wall-clock seconds for the whole notebook.
        cell_timeout_s: wall-clock seconds for one cell.
        output_bytes: outputs kept from the whole notebook; the rest is cut off.
    """

    memory_bytes: int = 4 * 2**30
    processes: int = 256
    file_bytes: int = 256 * 2**20
    cpu_s: int = 900
    wall_s: float = 600.0
    cell_timeout_s: float = 300.0
    output_bytes: int = 4 * 2**20


class SandboxUnavailable(RuntimeError):
    """bubblewrap is missing or cannot make namespaces here; the message says what to do."""


def bwrap_path() -> str | None:
    """Path of the bwrap executable, or None."""
    return shutil.which("bwrap")


def require_bwrap() -> str:
    """The bwrap path, or SandboxUnavailable explaining how to get it, or why it cannot make namespaces here."""
    path = bwrap_path()
    if path is None:
        raise SandboxUnavailable(
            "bubblewrap is not installed, so student code cannot be sandboxed. Install it "
            "('apt-get install bubblewrap'), or pass --unsafe to run student code with your own "
            "permissions (never for a real class)."
        )
    problem = namespaces_problem(path)
    if problem:
        raise SandboxUnavailable(problem)
    return path


USERNS_SETTINGS = (  # (sysctl, value that forbids unprivileged user namespaces, how to allow them)
    ("kernel.apparmor_restrict_unprivileged_userns", "1",
     "sudo sysctl -w kernel.apparmor_restrict_unprivileged_userns=0, or an AppArmor profile that lets bwrap use "
     "userns"),
    ("kernel.unprivileged_userns_clone", "0", "sudo sysctl -w kernel.unprivileged_userns_clone=1"),
    ("user.max_user_namespaces", "0", "sudo sysctl -w user.max_user_namespaces=15000"),
)
_PROBED: dict[str, str] = {}


def _sysctl(name: str) -> str | None:
    try:
        return Path("/proc/sys", *name.split(".")).read_text().strip()
    except OSError:
        return None


def userns_message(error: str, read=_sysctl) -> str:
    """One line saying why bubblewrap could not make its namespaces, naming the kernel setting to change."""
    for name, forbids, fix in USERNS_SETTINGS:
        if read(name) == forbids:
            return (f"bubblewrap cannot create the sandbox's user namespace: this kernel sets {name} = {forbids}, "
                    f"which forbids it for unprivileged users. Allow it ({fix}), or pass --unsafe to run student "
                    "code unsandboxed (never for a real class).")
    return (f"bubblewrap cannot create the sandbox's namespaces here ({error or 'no reason given'}). If this is a "
            "container, allow user namespaces in it (e.g. run it with --privileged, or a seccomp profile that allows "
            "clone(CLONE_NEWUSER)); or pass --unsafe (never for a real class).")


def namespaces_problem(bwrap: str) -> str:
    """'' if ``bwrap`` can make the sandbox's namespaces as the kernel's user, else one line saying why not (probed
    once per process)."""
    if bwrap not in _PROBED:
        user = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups", "--"] if _drops_privileges() \
            else []
        try:
            proc = subprocess.run([*user, bwrap, "--unshare-all", "--die-with-parent", "--ro-bind", "/", "/",
                                   "--proc", "/proc", "--dev", "/dev", "true"],
                                  capture_output=True, text=True, timeout=30, cwd="/")
            ok, error = proc.returncode == 0, (proc.stderr.strip().splitlines() or [""])[-1]
        except (OSError, subprocess.TimeoutExpired) as exc:
            ok, error = False, str(exc)
        _PROBED[bwrap] = "" if ok else userns_message(error)
    return _PROBED[bwrap]


def _library_paths() -> list[Path]:
    """What the kernel must read: the Python installation and grasplab with its scenes."""
    paths = {Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve(),
             Path(grasplab.__file__).resolve().parent, scene_path().resolve().parent.parent}
    for entry in sys.path:
        p = Path(entry).resolve() if entry else None
        if p and p.is_dir() and "site-packages" in p.parts:
            paths.add(p)
    return sorted(paths)


class Cgroup:
    """A pids (and memory) cgroup for one sandbox, if this machine lets us create one."""

    def __init__(self, limits: Limits) -> None:
        self.dirs: list[Path] = []
        name = f"grasplab-{uuid.uuid4().hex[:12]}"
        for root, key, value in ((PIDS_CGROUP, "pids.max", limits.processes),
                                 (MEMORY_CGROUP, "memory.limit_in_bytes", 2 * limits.memory_bytes)):
            try:
                path = root / name
                path.mkdir()
                (path / key).write_text(str(value))
                self.dirs.append(path)
            except OSError:
                continue

    @property
    def limits_processes(self) -> bool:
        """Whether a pids cgroup caps this sandbox's processes."""
        return any(d.parent == PIDS_CGROUP for d in self.dirs)

    def enter_command(self) -> str:
        """Shell code that moves the current process into the cgroups."""
        return "; ".join(f"echo $$ > {d / 'cgroup.procs'}" for d in self.dirs)

    def kill_all(self) -> None:
        """SIGKILL every process still in the sandbox's cgroups (fork-bomb children included)."""
        for _ in range(50):
            pids = []
            for d in self.dirs:
                try:
                    pids += [int(p) for p in (d / "cgroup.procs").read_text().split()]
                except OSError:
                    continue
            if not pids:
                return
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
            time.sleep(0.05)

    def remove(self) -> None:
        self.kill_all()
        for d in self.dirs:
            try:
                d.rmdir()
            except OSError:
                pass  # a process is still in it; the kernel will reap it when it exits


NOBODY = 65534  # the host user a sandbox runs as when the grader is root


def _drops_privileges() -> bool:
    """Whether the kernel is started as root and must first become ``nobody`` on the host."""
    return os.geteuid() == 0


def kernel_argv(*, work: Path, harness: Path, channel: Path, limits: Limits, sandboxed: bool,
                cgroup: Cgroup | None, mounts: Path | None = None) -> list[str]:
    """The argv of the kernelspec: cgroup, privilege drop, rlimits, bubblewrap, ipykernel.

    Everything after ``env -i`` starts from an empty environment, so no process in or around the
    sandbox (bubblewrap's own included, which the kernel can see in ``/proc``) carries the
    grader's environment or the course secret. A root grader becomes ``nobody`` on the host
    before bubblewrap starts, so that the sandbox owns no host file; the library folders it
    needs (the Python installation may live under a private ``/root``) are first bind-mounted,
    in a mount namespace of their own, onto folders under ``mounts`` that ``nobody`` can reach.
    """
    env = {
        "HOME": "/tmp", "MPLCONFIGDIR": "/tmp/matplotlib", "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa",
        "PYTHONPATH": str(harness), "GRASPLAB_HARNESS_DIR": str(harness), "GRASPLAB_CHANNEL": str(channel),
        "PYTHONDONTWRITEBYTECODE": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
        "PATH": f"{Path(sys.executable).parent}:/usr/local/bin:/usr/bin:/bin", "LANG": "C.UTF-8",
        "GRASPLAB_RENDERING": "off",  # graded runs draw nothing; feedback shows the frames the student handed in
        "NBGRADER_EXECUTION": "autograde",  # the notebook may skip its own long studies, as under nbgrader
        "LP_NUM_THREADS": "1",  # one llvmpipe thread: the grader already runs one kernel per core
    }
    kernel = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    # The pids cgroup caps this sandbox; the per-user rlimit is only the fallback without one.
    nproc = 8 * limits.processes if cgroup is not None and cgroup.limits_processes else limits.processes
    rlimits = ["prlimit", f"--as={limits.memory_bytes}", f"--fsize={limits.file_bytes}",
               f"--cpu={limits.cpu_s}", f"--nproc={nproc}", "--"]
    if not sandboxed:
        argv = rlimits + ["env", "-i", *[f"{k}={v}" for k, v in env.items()], *kernel]
        return _wrap(argv, cgroup, [])
    drop = _drops_privileges()
    prepare, binds = [], []
    for index, path in enumerate(_library_paths()):
        source = path
        if drop:
            if mounts is None:
                raise ValueError("a root grader needs a mounts folder for the library bind mounts")
            source = mounts / str(index)
            source.mkdir(parents=True, exist_ok=True)
            prepare.append(f"mount --bind {_shell_quote(str(path))} {_shell_quote(str(source))}")
        binds += ["--ro-bind", str(source), str(path)]
    sandbox = [require_bwrap(), "--unshare-all", "--die-with-parent", "--new-session", "--cap-drop", "ALL",
               "--uid", str(NOBODY), "--gid", str(NOBODY), "--hostname", "sandbox", "--clearenv",
               "--ro-bind", "/usr", "/usr", "--ro-bind", "/etc", "/etc",
               "--symlink", "usr/bin", "/bin", "--symlink", "usr/lib", "/lib", "--symlink", "usr/lib64", "/lib64",
               "--symlink", "usr/sbin", "/sbin", "--proc", "/proc", "--dev", "/dev", "--tmpfs", "/tmp", *binds,
               "--bind", str(work), str(work), "--ro-bind", str(harness), str(harness),
               "--ro-bind", str(channel.parent), str(channel.parent), "--chdir", str(work)]
    for key, value in {**env, "GRASPLAB_PID_NAMESPACE": "1"}.items():  # the records' sender stops all but pid 1
        sandbox += ["--setenv", key, value]
    user = (["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups", "--"] if drop else [])
    inner = ["env", "-i", *user, *rlimits, *sandbox, *kernel]
    if not drop:
        return _wrap(inner, cgroup, [])
    body = " && ".join([*prepare, "exec " + " ".join(_shell_quote(a) for a in inner)])
    return _wrap(["unshare", "--mount", "--propagation", "private", "/bin/sh", "-c", body], cgroup,
                 ["chmod 644 {connection_file}"])


def _wrap(argv: list[str], cgroup: Cgroup | None, setup: list[str]) -> list[str]:
    """``argv`` started by a shell that first joins the cgroups and runs ``setup``."""
    steps = [cgroup.enter_command()] if cgroup is not None and cgroup.dirs else []
    steps += setup
    if not steps:
        return argv
    return ["/bin/sh", "-c", "; ".join([*steps, "exec " + " ".join(_shell_quote(a) for a in argv)])]


def _shell_quote(arg: str) -> str:
    return arg if arg == "{connection_file}" else "'" + arg.replace("'", "'\\''") + "'"


def ipc_connection(folder: Path) -> dict[str, str]:
    """Kernel manager settings that put a kernel's connection file and its ZeroMQ sockets in ``folder``.

    The sockets are unix sockets (jupyter's ``ipc`` transport), not TCP ports: only a process that can reach
    ``folder`` can talk to the kernel, and ipykernel has no plain-text TCP to warn about.
    """
    return {"transport": "ipc", "ip": str(folder / "kernel-ipc"), "connection_file": str(folder / "kernel.json")}


def write_kernelspec(directory: Path, argv: list[str]) -> str:
    """Write a kernelspec with ``argv`` under ``directory``; return its name."""
    name = "grasplab-sandbox"
    spec = directory / name
    spec.mkdir(parents=True, exist_ok=True)
    (spec / "kernel.json").write_text(json.dumps({"argv": argv, "display_name": "grasplab sandbox",
                                                  "language": "python"}), encoding="utf-8")
    return name

