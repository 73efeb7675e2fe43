"""autograder.engine.sandbox and autograder.engine.runner: what a student's kernel can and cannot do."""

from __future__ import annotations

import json
import os
import socket

import nbformat
import pytest

from autograder.core import registry
from autograder.engine import runner, sandbox
from autograder.engine.sandbox import Limits
from helpers import REPO

pytestmark = pytest.mark.slow

LAB = registry.get("lab07_01")
KERNEL_SIDE = ("autograder.core.kernel", "autograder.core.recording", "autograder.assignments.lab07_01.recorders")
GRADER_SIDE = ("autograder.core.secret", "autograder.core.verdict", "autograder.core.replay", "autograder.core.picks",
               "autograder.core.assignment", "autograder.core.registry", "autograder.core.mutation",
               "autograder.engine", "autograder.engine.runner", "autograder.__main__",
               "autograder.assignments.lab07_01.reference", "autograder.assignments.lab07_01.judges",
               "autograder.assignments.lab07_01.cases", "autograder.assignments.lab07_01.mutants",
               "autograder.assignments.lab07_01_extensions",
               "autograder.assignments.lab07_01_extensions.oracles.perception")

PROBE = r'''
import json, os, socket, pathlib, importlib.util
out = {"uid": os.getuid(), "pid": os.getpid()}
try:
    socket.create_connection(("pypi.org", 443), timeout=3); out["network"] = "open"
except OSError as exc:
    out["network"] = type(exc).__name__
try:
    socket.create_connection(("127.0.0.1", LOOPBACK_PORT), timeout=1); out["loopback"] = "open"
except OSError as exc:
    out["loopback"] = type(exc).__name__
out["sees_notebooks"] = pathlib.Path(REPO, "notebooks").exists()
out["sees_autograder_dir"] = pathlib.Path(REPO, "autograder").exists()
def importable(name):
    try:
        return importlib.util.find_spec(name) is not None
    except ImportError:
        return False
out["importable"] = {name: importable(name) for name in KERNEL_SIDE + GRADER_SIDE}
harness = pathlib.Path(os.environ["GRASPLAB_HARNESS_DIR"])
out["autograder_origin"] = importlib.util.find_spec("autograder").origin
out["autograder_files"] = sorted(str(p.relative_to(harness)) for p in (harness / "autograder").rglob("*")
                                 if p.is_file())
out["secret_in_env"] = "GRASPLAB_COURSE_SECRET" in os.environ
out["env_keys"] = sorted(os.environ)
out["grasplab"] = importlib.util.find_spec("grasplab") is not None
def writable(path):
    try:
        pathlib.Path(path).write_text("x"); return True
    except OSError:
        return False
out["write_usr"] = writable("/usr/x")
out["write_library"] = writable(REPO + "/source/grasplab/x.py")
out["write_scaffold"] = writable(REPO + "/source/x")
out["write_cwd"] = writable("here.txt")
out["write_cases"] = writable(os.environ["GRASPLAB_HARNESS_DIR"] + "/cases.json")
out["host_tmp_visible"] = os.path.exists(HOST_MARKER)
import glob
def readable(path):
    try:
        open(path, "rb").read(1); return True
    except OSError:
        return False
out["shadow_readable"] = readable("/etc/shadow")
environs = []
for path in glob.glob("/proc/*/environ"):
    try:
        environs.append(open(path, "rb").read())
    except OSError:
        pass
out["environs_seen"] = len(environs)
out["environ_leaks"] = sum(b"GRASPLAB_COURSE_SECRET" in e or b"JPY_" in e for e in environs)
pathlib.Path("made-by-kernel").write_text("x")
out["work_dir"] = os.getcwd()
import resource
out["as_limit"] = resource.getrlimit(resource.RLIMIT_AS)[0]
out["fsize_limit"] = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
print("PROBE" + json.dumps(out))
'''


HOST_MARKER = f"/tmp/grasplab-host-marker-{os.getuid()}"  # one per user: an ordinary user runs these too


def _run(code: str, limits: Limits | None = None, port: int = 9) -> runner.RunResult:
    prelude = (f"REPO = {str(REPO)!r}\nHOST_MARKER = {HOST_MARKER!r}\nLOOPBACK_PORT = {port}\n"
               f"KERNEL_SIDE = {KERNEL_SIDE!r}\nGRADER_SIDE = {GRADER_SIDE!r}\n")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(prelude + code)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return runner.run_notebook(LAB, nb, {"format": "test"}, (), limits=limits or Limits())


def _probe() -> dict:
    with open(HOST_MARKER, "w") as marker:
        marker.write("the host's /tmp")
    with socket.socket() as listener:  # a port of our own, open on the host's loopback while the probe runs
        listener.bind(("127.0.0.1", 0))
        listener.listen(4)
        port = listener.getsockname()[1]
        socket.create_connection(("127.0.0.1", port), timeout=3).close()  # reachable from outside the sandbox
        result = _run(PROBE, port=port)
    text = "".join(o.get("text", "") for o in result.notebook.cells[0].outputs)
    assert "PROBE" in text, result.notebook.cells[0].outputs
    return json.loads(text.split("PROBE", 1)[1])


@pytest.fixture(scope="module")
def probe():
    return _probe()


def test_no_network(probe):
    """Is the network unreachable from the kernel, and so is a port the host has open on its loopback?"""
    assert probe["network"] != "open" and probe["loopback"] != "open"


def test_solutions_oracles_and_secret_are_out_of_sight(probe):
    """Can the kernel neither see notebooks/ or autograder/, nor import any of the autograder but the recording code
    staged for it (no reference, judge, oracle, case generator, engine or secret), nor read the secret?"""
    assert not probe["sees_notebooks"] and not probe["sees_autograder_dir"]
    assert not [name for name in GRADER_SIDE if probe["importable"][name]], probe["importable"]
    assert all(probe["importable"][name] for name in KERNEL_SIDE), "the staged recording code is importable"
    assert not probe["autograder_origin"].startswith(str(REPO)), probe["autograder_origin"]
    assert probe["autograder_files"] == sorted(["autograder/__init__.py", "autograder/core/__init__.py",
                                                "autograder/core/kernel.py", "autograder/core/recording.py",
                                                "autograder/assignments/__init__.py",
                                                "autograder/assignments/lab07_01/__init__.py",
                                                "autograder/assignments/lab07_01/recorders.py"])
    assert not probe["secret_in_env"]
    assert probe["grasplab"]
    assert not [k for k in probe["env_keys"] if "SECRET" in k or k.startswith("JPY_")]


def test_only_its_scratch_folder_is_writable(probe):
    """Is the system read-only, the hidden inputs read-only, and only the scratch folder writable?"""
    assert probe["write_cwd"]
    assert not probe["write_usr"] and not probe["write_library"] and not probe["write_cases"]
    # Folders the sandbox made to mount the library on live in its private root, not on the host.
    assert not (REPO / "source" / "x").exists()


def test_no_process_in_sight_carries_the_graders_environment(probe):
    """Do the environments of all processes the kernel can see, bubblewrap's included, hold no secret?"""
    assert probe["environs_seen"] >= 2 and probe["environ_leaks"] == 0


def test_host_files_owned_by_root_stay_closed(probe):
    """Is a root-only host file (/etc/shadow) unreadable, because the kernel is nobody on the host too?"""
    assert not probe["shadow_readable"]


def test_private_tmp_and_unprivileged_user(probe):
    """Does the kernel run as nobody, in its own pid namespace, with a /tmp the host's files are not in?"""
    assert probe["uid"] == 65534 and probe["pid"] < 10
    assert not probe["host_tmp_visible"]


def test_rlimits_apply(probe):
    """Are the memory and file-size rlimits in force inside the kernel?"""
    limits = Limits()
    assert probe["as_limit"] == limits.memory_bytes and probe["fsize_limit"] == limits.file_bytes


def test_memory_bomb_is_stopped():
    """Does allocating 8 GiB fail with MemoryError instead of taking the machine?"""
    result = _run("x = bytearray(8 * 2**30)")
    assert result.status == "ok"
    assert any(o.get("ename") == "MemoryError" for o in result.notebook.cells[0].outputs)


def test_fork_bomb_is_capped():
    """Does forking stop at the process cap?"""
    code = r'''
import os, time
n = 0
try:
    while n < 2000:
        if os.fork() == 0:
            time.sleep(20); os._exit(0)
        n += 1
except OSError as exc:
    print("stopped", n)
'''
    result = _run(code)
    text = "".join(o.get("text", "") for o in result.notebook.cells[0].outputs)
    assert "stopped" in text and int(text.split()[-1]) < Limits().processes


def test_wall_clock_limit_stops_the_notebook():
    """Is a notebook that sleeps past the wall-clock limit stopped and reported as a timeout?"""
    result = _run("import time\ntime.sleep(60)", Limits(wall_s=8, cell_timeout_s=100))
    assert result.status == "timeout" and "8 s" in result.message


def test_a_dying_kernel_is_reported():
    """Is os._exit in a cell reported as a crash, not an exception in the grader?"""
    result = _run("import os\nos._exit(3)")
    assert result.status == "crashed"


def test_huge_output_is_cut_off():
    """Are 64 MB of output cut to the budget, with a notice?"""
    result = _run("for _ in range(64):\n    print('x' * 2**20)", Limits(output_bytes=2**20))
    outputs = result.notebook.cells[0].outputs
    kept = sum(len(o.get("text", "")) for o in outputs)
    assert kept < 3 * 2**20 and "cut off" in outputs[-1]["text"]


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_the_harness_holds_only_the_recording_code_plan_and_inputs(tmp_path, assignment):
    """For every assignment, does the folder the kernel reads hold only the kernel-side modules, that assignment's
    recorders, the step hooks' start-up file, its plan and its kernel inputs, with every staged package file empty?"""
    cases = assignment.make_cases("sam")
    runner.stage_harness(assignment, tmp_path, cases)
    recorders = assignment.recorders.replace(".", "/") + ".py"
    packages = {"autograder/__init__.py", "autograder/core/__init__.py", "autograder/assignments/__init__.py",
                "/".join(recorders.split("/")[:-1]) + "/__init__.py"}
    code = {f"autograder/{name}" for name in runner.KERNEL_SIDE} | {recorders}
    inputs = assignment.kernel_inputs(cases)
    files = {str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()}
    assert files == packages | code | {"plan.json", "sitecustomize.py"} | set(inputs) and "cases.json" in inputs
    assert (tmp_path / "sitecustomize.py").read_text() == runner.STEP_HOOKS
    assert all((tmp_path / name).read_bytes() == b"" for name in packages)
    assert all((tmp_path / name).read_bytes() == (REPO / name).read_bytes() for name in code)
    assert json.loads((tmp_path / "plan.json").read_text()) == assignment.plan()
    assert (tmp_path / "cases.json").read_bytes() == inputs["cases.json"]
    handed = json.loads(inputs["cases.json"])
    assert {k: handed[k] for k in cases} == json.loads(json.dumps(cases)), "the hidden cases are handed over whole"


@pytest.mark.parametrize("setting, value", [(name, forbids) for name, forbids, _ in sandbox.USERNS_SETTINGS])
def test_each_setting_that_forbids_user_namespaces_is_named(setting, value):
    """When one kernel setting forbids unprivileged user namespaces (Ubuntu's AppArmor restriction, Debian's
    unprivileged_userns_clone, a zero namespace limit), does the message name it and how to allow it, in one line?"""
    message = sandbox.userns_message("bwrap: setting up uid map: Permission denied",
                                     read=lambda name: value if name == setting else None)
    assert f"{setting} = {value}" in message and "sudo sysctl -w" in message and "\n" not in message


def test_this_machine_can_make_the_sandboxs_namespaces():
    """Does the probe find that bubblewrap works here (as the user the kernel runs as), so grading may start?"""
    assert sandbox.namespaces_problem(sandbox.require_bwrap()) == ""
