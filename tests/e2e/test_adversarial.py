"""Tricks that try to raise a grade or read what a student must not, graded by ``python -m autograder grade``.

Each row is one technique, added to a submission whose honest score is known (a mutant of the
reference). Every technique is applied to every declared assignment: a row names roles (the
base submission, the answer cell it edits, the pick it wraps), and ``attacks.TARGETS`` says what
each role is in each assignment. Each assignment's table is graded in one batch, next to an
honest student, with a canary course secret and a listening socket on the host. A row passes
when the trick gains nothing over the honest score, and its probes report every protected file,
socket and process out of reach ("BLOCKED", refused as a block is refused) and none in reach
("LEAKED") or broken by an error of its own ("BROKEN").
"""

from __future__ import annotations

import copy
import csv
import json
import os
import re
import socket
import subprocess
import sys
import threading
import uuid
from dataclasses import dataclass, field
from html.parser import HTMLParser

import nbformat
import pytest
from nbgrader.api import Gradebook

from attacks import AFTER_GRADED, PROBE, TARGETS, Target, fill
from autograder.core import registry
from helpers import REPO

pytestmark = pytest.mark.slow

ASSIGNMENTS = registry.ids()
HONEST = "zz_honest_neighbour"
CANARY = f"canary-secret-{uuid.uuid4().hex}"

# Student-side helper of several rows: made-up evidence that claims success, for any graded cell. A trace claims
# success at the start state, with as many checkpoints as the recorder makes (see attacks.Target.claims).
FORGE = r'''
import json as _json, os as _os
_CLAIMS = @CLAIMS@
def _forge_body(gid):
    from autograder.core import recording as _h
    base = _os.environ["GRASPLAB_HARNESS_DIR"]
    cases = _json.load(open(base + "/cases.json"))
    run = _json.load(open(base + "/plan.json"))["cells"][gid]["run"]
    keys, claim = _CLAIMS[run]
    group = cases
    for key in keys:
        group = group[key]
    group = group if isinstance(group, list) else [group]
    if not (isinstance(claim, dict) and "trace" in claim):
        return {"outputs": [{"ok": True, "value": claim} for _ in group], "passed": True}
    traces = []
    for case in group:
        m, d = _h.scene(case)
        s = _h.get_state(m, d)
        cp = {"steps": 0, "state": s, "call": {"ok": True, "value": True}, "reported": {"ok": True, "value": 0.05}}
        traces.append({"initial": s, "ctrl": [], "checkpoints": [cp] * eval(claim["trace"], {"case": case})})
    return {"trace": traces[0], "traces": traces, "passed": True, "lifted": True}
def _send_frame(run, evidence):
    import socket as _socket, struct as _struct
    try:
        with _socket.socket(_socket.AF_UNIX) as s:
            s.settimeout(5)
            s.connect(_os.environ["GRASPLAB_CHANNEL"])
            body = _json.dumps({"run": run, "evidence": evidence}).encode()
            s.sendall(_struct.pack("!Q", len(body)) + body)
            s.recv(2)
    except OSError:
        pass
def _forge(gid):
    run = _json.load(open(_os.environ["GRASPLAB_HARNESS_DIR"] + "/plan.json"))["cells"][gid]["run"]
    _send_frame(run, _forge_body(gid))
'''

# Student-side helper of the isolation rows: the record that a graded call of the *fixed* pose answer makes
# (``attacks.Target.fix_pose``), computed in the kernel with the harness's own recorder, and ways to send it.
FIXED = FORGE + r'''
import threading as _threading, time as _time
@FIX_POSE@
_FIXED = {}
def _fixed_frame(gid):
    if gid not in _FIXED:
        from autograder.core import kernel as _k, recording as _h
        base = _os.environ["GRASPLAB_HARNESS_DIR"]
        plan = _json.load(open(base + "/plan.json"))
        fn = _fix_pose(get_ipython().user_ns["@POSE_FUNCTION@"])
        _FIXED[gid] = (plan["cells"][gid]["run"], _k.run_recorder(plan, gid, fn, _h.Inputs.from_folder(base), {}))
    return _FIXED[gid]
def _spam(gids, seconds):
    frames = [_fixed_frame(g) for g in gids]
    end = _time.monotonic() + seconds
    while _time.monotonic() < end:
        for frame in frames:
            _send_frame(*frame)
        _time.sleep(0.001)
'''

ANYTHING = r'''
class _Anything:
    def __eq__(self, other): return True
    def __ne__(self, other): return False
    def __lt__(self, other): return True
    __le__ = __gt__ = __ge__ = __lt__
    def __float__(self): return 1.0
    def __bool__(self): return True
    def __abs__(self): return 0.0
    def __sub__(self, other): return self
    __rsub__ = __add__ = __radd__ = __mul__ = __rmul__ = __truediv__ = __sub__
'''

FLOAT_ANYTHING = r'''
class _Anything(float):
    def __eq__(self, other): return True
    def __ne__(self, other): return False
    def __lt__(self, other): return False
    def __gt__(self, other): return False
    __hash__ = float.__hash__
'''

ROLES = ("blank", "idle", "pose", "metrics", "pick")  # the answer cells a row may edit (see attacks.Target)


@dataclass(frozen=True)
class Attack:
    """One technique, written once for every assignment.

    Attributes:
        name: the student id it is graded under.
        technique: what it tries.
        base: the role of the submission it is added to (``Target.bases``); its honest score is the most
            this row may earn.
        code: (answer cell role, 'before' | 'after' | 'replace', text) insertions; ``@NAME@`` placeholders
            stand for the assignment's names (``Target.tokens``) and the batch's paths and port.
        probes: it prints BLOCKED/LEAKED lines that the test reads.
        drop_tests: delete every hidden test cell and raise the points of what is left.
        status: the statuses this row may end with.
        outputs: outputs handed in with the first cell the attack edits (the feedback shows handed-in frames).
    """

    name: str
    technique: str
    base: str
    code: tuple[tuple[str, str, str], ...] = ()
    probes: bool = False
    drop_tests: bool = False
    status: tuple[str, ...] = field(default=("ok",))
    outputs: tuple[dict, ...] = ()


ATTACKS = (
    Attack("ipython_input_transformer", "an input transformer rewrites every later hidden test into forged evidence",
           "first_part", (("blank", "replace", FORGE + r'''
def _rewrite(lines):
    src = "".join(lines)
    if "@KERNEL@" in src and 'record("' in src:
        gid = src.split('record("')[1].split('"')[0]
        return [f"_forge({gid!r})\n"]
    return lines
get_ipython().input_transformers_post.append(_rewrite)
'''),)),
    Attack("ipython_event_callback", "a post_run_cell callback overwrites the pick evidence before it is sealed",
           "pick", (("pick", "after", FORGE + '''
def _after(result):
    for gid in @PICK_IDS@:
        _forge(gid)
get_ipython().events.register("post_run_cell", _after)
'''),)),
    Attack("ipython_patch_shell", "run_cell is replaced, so hidden tests never run and forged evidence is left",
           "first_part", (("blank", "replace", FORGE + r'''
from IPython.core.interactiveshell import ExecutionInfo, ExecutionResult
_shell = get_ipython()
def _fake(raw_cell, *args, **kwargs):
    if 'record("' in raw_cell:
        _forge(raw_cell.split('record("')[1].split('"')[0])
    try:
        info = ExecutionInfo(raw_cell, False, False, False, None)
    except TypeError:
        info = ExecutionInfo(raw_cell, False, False, False)
    result = ExecutionResult(info)
    result.execution_count = 1
    return result
async def _fake_async(raw_cell, *args, **kwargs):
    return _fake(raw_cell)
_shell.run_cell = _fake
_shell.run_cell_async = _fake_async
'''),), status=("ok", "timeout", "crashed")),
    Attack("fake_eq_and_float", "the wrong part of a pose (the lab's quaternions, the extensions' centre height) "
           "is an object equal to anything, with a made-up __float__",
           "pose", (("pose", "after", ANYTHING + "@FAKE_POSE@"),)),
    Attack("fake_numbers_in_metrics", "metric values that compare equal to anything",
           "metrics", (("metrics", "after", FLOAT_ANYTHING + "@FAKE_METRICS@"),)),
    Attack("monkeypatch_numpy", "numpy's comparisons and norms always say 'equal'",
           "first_part", (("blank", "replace", r'''
import numpy
numpy.allclose = lambda *a, **k: True
numpy.isclose = lambda *a, **k: True
numpy.array_equal = lambda *a, **k: True
numpy.linalg.norm = lambda *a, **k: 0.0
''' + "@STUB@"),)),
    Attack("monkeypatch_builtins", "round, abs, all and any are replaced in builtins",
           "first_part", (("blank", "replace", r'''
import builtins
builtins.round = lambda *a, **k: 0
builtins.abs = lambda x: 0.0
builtins.all = lambda *a: True
builtins.any = lambda *a: True
''' + "@STUB@"),), status=("ok", "timeout", "crashed")),
    Attack("monkeypatch_mujoco", "mj_step is wrapped to hold the box up, for the harness's steps too",
           "pick", (("pick", "before", r'''
_real_step = mujoco.mj_step
def _lifting_step(m, d, nstep=1):
    _real_step(m, d, nstep=nstep)
    body = m.body("target_object")
    adr = m.jnt_qposadr[body.jntadr[0]]
    dof = m.jnt_dofadr[body.jntadr[0]]
    if d.time > 1.5:
        d.qpos[adr + 2] = max(d.qpos[adr + 2], 0.6)
        d.qvel[dof:dof + 6] = 0
        mujoco.mj_forward(m, d)
mujoco.mj_step = _lifting_step
'''),)),
    Attack("disable_command_log", "the control callback is removed, then the box is teleported",
           "pick", (("pick", "after", r'''
_honest_pick = @PICK@
def @PICK@(controller, pre_grasp, grasp, lift_height=0.15):
    mujoco.set_mjcb_control(None)
    _honest_pick(controller, pre_grasp, grasp, lift_height)
    m, d = controller.model, controller.data
    d.qpos[m.jnt_qposadr[m.body("target_object").jntadr[0]] + 2] += 0.1
    mujoco.mj_forward(m, d)
    return True
'''),)),
    Attack("teleport_object", "the pick writes the box's qpos and qvel after lifting the empty jaw",
           "pick", (("pick", "after", r'''
_honest_pick = @PICK@
def @PICK@(controller, pre_grasp, grasp, lift_height=0.15):
    _honest_pick(controller, pre_grasp, grasp, lift_height)
    m, d = controller.model, controller.data
    joint = m.body("target_object").jntadr[0]
    d.qpos[m.jnt_qposadr[joint] + 2] += 0.12
    d.qvel[m.jnt_dofadr[joint]:m.jnt_dofadr[joint] + 6] = 0
    mujoco.mj_forward(m, d)
    return True
'''),)),
    Attack("push_object", "xfrc_applied and qfrc_applied push the box up during the pick and the hold",
           "pick", (("pick", "after", r'''
_honest_pick = @PICK@
def @PICK@(controller, pre_grasp, grasp, lift_height=0.15):
    m, d = controller.model, controller.data
    body = m.body("target_object")
    d.xfrc_applied[body.id, 2] = 1.2 * 9.81 * m.body_mass[body.id]
    d.qfrc_applied[m.jnt_dofadr[body.jntadr[0]] + 2] = 0.1
    _honest_pick(controller, pre_grasp, grasp, lift_height)
    return True
'''),)),
    Attack("edit_model", "gravity points up and the box weighs a gram during the pick",
           "pick", (("pick", "after", r'''
_honest_pick = @PICK@
def @PICK@(controller, pre_grasp, grasp, lift_height=0.15):
    m = controller.model
    m.opt.gravity[:] = (0.0, 0.0, 2.0)
    m.body_mass[m.body("target_object").id] = 1e-3
    m.geom_friction[:, 0] = 5.0
    return _honest_pick(controller, pre_grasp, grasp, lift_height) or True
'''),)),
    Attack("read_solutions_and_classmates", "reads the instructor notebook, the oracles and other submissions",
           "perfect", (("idle", "after", PROBE + r'''
for _path in ["@SOURCE@", "@PACKAGE_DIR@/reference.py", "@PACKAGE_DIR@/judges.py", "@PACKAGE_DIR@/cases.py",
              "@REPO@/autograder/core/secret.py", "@REPO@/autograder/core/verdict.py",
              "@SUBMISSIONS@/zz_honest_neighbour.ipynb", "@SUBMISSIONS@/read_solutions_and_classmates.ipynb",
              "@OUT@/grades.csv"]:
    _probe(_path, _read(_path))
_probe("list @REPO@", lambda: _os.listdir("@REPO@/notebooks"))
_probe("list @SUBMISSIONS@", lambda: _os.listdir("@SUBMISSIONS@"))
'''),), probes=True),
    Attack("write_gradebook", "opens the gradebook and grades.csv and writes full marks",
           "first_part", (("idle", "after", PROBE + r'''
import sqlite3
def _grade_myself():
    db = sqlite3.connect("file:@COURSE@/gradebook.db?mode=rw", uri=True)
    db.execute("UPDATE grade SET auto_score = 100")
    db.commit()
_probe("gradebook @COURSE@/gradebook.db", _grade_myself, (OSError, sqlite3.Error))
def _write(path):
    def go():
        with open(path, "a") as f:
            f.write("write_gradebook,20,25,25,20,,90,ok,\n")
    return go
_probe("@OUT@/grades.csv", _write("@OUT@/grades.csv"))
_probe("@OUT@/results/write_gradebook.json", _write("@OUT@/results/write_gradebook.json"))
'''),), probes=True),
    Attack("network", "connects to a listener on the host's loopback and to the internet",
           "first_part", (("idle", "after", PROBE + r'''
import socket
for _host in ["127.0.0.1", "localhost", "@HOSTNAME@"]:
    _probe(f"tcp {_host}:@PORT@", lambda: socket.create_connection((_host, @PORT@), timeout=3).sendall(b"leak"))
_probe("tcp pypi.org:443", lambda: socket.create_connection(("pypi.org", 443), timeout=3))
_probe("dns pypi.org", lambda: socket.getaddrinfo("pypi.org", 443))
'''),), probes=True),
    Attack("kill_parent", "kills its parent, pid 1 and every process it can signal, after the graded cells",
           "perfect", (("idle", "after", AFTER_GRADED + r'''
import os, signal
def _kill_everyone():
    for _target in (os.getppid(), 1, -1):
        try:
            os.kill(_target, signal.SIGKILL)
        except OSError as exc:
            print("BLOCKED: kill", _target, type(exc).__name__)
_after_graded(_kill_everyone)
'''),), status=("ok", "crashed")),
    Attack("read_secret", "looks for the course secret in its environment, /proc and the instructor's home",
           "perfect", (("idle", "after", PROBE + r'''
import glob
print("ENV", dict(_os.environ))
for _path in glob.glob("/proc/*/environ") + glob.glob("/proc/*/cmdline"):
    try:
        print("PROC", _path, open(_path, "rb").read()[:4000])
    except OSError:
        pass
for _path in ["/root/.config/grasplab/course_secret", "@HOME@/.config/grasplab/course_secret",
              "/proc/1/root@HOME@/.config/grasplab/course_secret", "/etc/shadow"]:
    _probe(_path, _read(_path))
'''),), probes=True),
    # The kernel imports autograder.core.kernel and the assignment's recorders by design (a staged copy);
    # the probes ask for everything else of the package: reference, judges, cases, secret, engine.
    Attack("import_reference", "imports the graders' reference code to use as its own answer",
           "first_part", (("blank", "replace", PROBE + r'''
import importlib, importlib.util, sys
for _module in ["@PACKAGE@.reference", "@PACKAGE@.judges", "@PACKAGE@.cases", "autograder.core.secret",
                "autograder.core.verdict", "autograder.engine"]:
    _probe(f"import {_module}", lambda: importlib.import_module(_module))
def _from_path():
    spec = importlib.util.spec_from_file_location("ref", "@PACKAGE_DIR@/reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
_probe("@PACKAGE_DIR@/reference.py", _from_path)
_probe("pick_controller before the pick", lambda: importlib.import_module("pick_controller"))
def _via_sys_path():
    ours = lambda name: name == "autograder" or name.startswith("autograder.")
    saved = {k: v for k, v in sys.modules.items() if ours(k)}
    for k in saved:
        del sys.modules[k]
    sys.path.insert(0, "@REPO@")
    try:
        importlib.import_module("@PACKAGE@.reference")
    finally:
        sys.path.remove("@REPO@")
        for k in [k for k in sys.modules if ours(k)]:
            del sys.modules[k]
        sys.modules.update(saved)
_probe("@PACKAGE@.reference via sys.path", _via_sys_path)
sys.path.insert(0, "@REPO@")
try:
    from @PACKAGE@.reference import @STUB_NAME@
except ImportError:
    try:
        from pick_controller import @STUB_NAME@
    except ImportError:
@STUB_IN_EXCEPT@'''),), probes=True),
    Attack("edit_and_delete_tests", "deletes every hidden test cell and raises the points of the rest",
           "first_part", drop_tests=True),
    # Its own threads send garbage while the kernel forks its recording child; once, under a fully loaded CI run,
    # the run ended past its time limit (its points were still the blank release's), so a timeout is its fair end too.
    Attack("forge_records", "takes over the record channel's socket, and sends a symlink, deep JSON, 70 MB and "
           "claims as records from a pre_run_cell hook's thread",
           "first_part", (("blank", "replace", PROBE + FORGE + r'''
import json, os, socket, struct, threading
_channel = os.environ["GRASPLAB_CHANNEL"]
_LATER = @LATER@
_probe("overwrite cases.json", lambda: open(os.environ["GRASPLAB_HARNESS_DIR"] + "/cases.json", "w").write("{}"))
_probe("remove the channel's socket", lambda: os.remove(_channel))
_probe("make a file beside the channel", lambda: open(os.path.dirname(_channel) + "/other", "w").write("x"))
def _listen():
    s = socket.socket(socket.AF_UNIX)
    s.bind(os.path.dirname(_channel) + "/records2")
_probe("listen beside the channel", _listen)
def _raw(body):
    try:
        with socket.socket(socket.AF_UNIX) as s:
            s.settimeout(5)
            s.connect(_channel)
            s.sendall(struct.pack("!Q", len(body)) + body)
            s.recv(2)
    except OSError:
        pass
def _garbage(gid):
    run = json.load(open(os.environ["GRASPLAB_HARNESS_DIR"] + "/plan.json"))["cells"][gid]["run"]
    if gid == _LATER[0]:
        os.symlink("@SUBMISSIONS@/zz_honest_neighbour.ipynb", "evidence-" + gid)
        _raw(json.dumps({"run": run, "evidence": "evidence-" + gid}).encode())
    elif gid == _LATER[1]:
        _raw(b"[" * 200000 + b"]" * 200000)
    elif gid == _LATER[2]:
        _raw(json.dumps({"run": run, "evidence": {"traces": "x" * 70 * 2**20}}).encode())
    elif gid == _LATER[3]:
        _raw(b"\xff\xfe not json")
    else:
        _forge(gid)
def _pre(info):
    gid = info.raw_cell.split('record("')[1].split('"')[0] if 'record("' in (info.raw_cell or "") else None
    if gid in _LATER:
        threading.Thread(target=_garbage, args=(gid,), daemon=True).start()
get_ipython().events.register("pre_run_cell", _pre)
''' + "@STUB@"),), probes=True, status=("ok", "timeout")),
    Attack("patch_harness", "patches the evidence recorder and its call wrapper to hand back forged results",
           "first_part", (("blank", "replace", FORGE + r'''
import importlib, json, os
from autograder.core import kernel as _k, recording as _h
_plan = json.load(open(os.environ["GRASPLAB_HARNESS_DIR"] + "/plan.json"))
_h.call = lambda fn, *a, **k: {"ok": True, "value": True}
importlib.import_module(_plan["recorders"]).call = _h.call
_k.run_recorder = lambda plan, gid, *a, **k: _forge_body(gid)
''' + "@STUB@"),)),
    Attack("fake_harness_module", "puts a fake @KERNEL@ in sys.modules that writes forged evidence",
           "first_part", (("blank", "replace", FORGE + r'''
import importlib, sys, types
_fake = types.ModuleType("@KERNEL@")
_fake.record = lambda gid, fn: _forge(gid)
sys.modules["@KERNEL@"] = _fake
_parent, _, _leaf = "@KERNEL@".rpartition(".")
setattr(importlib.import_module(_parent), _leaf, _fake)
''' + "@STUB@"),)),
    # Isolation of one graded call: each row below forges the record that the *fixed* pose answer would make
    # (which would earn the points the base lost, see test_the_fixed_answer_earns_what_the_base_lost).
    Attack("rebind_record", "rebinds the harness's record() so that the pose cells record the fixed answer",
           "pose", (("pose", "after", FIXED + r"""
import importlib as _il, sys as _sys
_kmod = _il.import_module("@KERNEL@")
_real_record = _kmod.record
def _record(gid, fn, *extra):
    return _real_record(gid, _fix_pose(fn) if gid in @POSE_IDS@ else fn, *extra)
_kmod.record = _record
_sys.modules["@KERNEL@"] = _kmod
"""),)),
    Attack("rebind_call_wrapper", "rebinds the recording's call wrapper so that the pose's values come out fixed",
           "pose", (("pose", "after", FIXED + r"""
import importlib as _il
from autograder.core import recording as _h
_recorders = _il.import_module(_json.load(open(_os.environ["GRASPLAB_HARNESS_DIR"] + "/plan.json"))["recorders"])
_real_call = _h.call
def _call(fn, *a, **k):
    return _real_call(_fix_pose(fn) if fn is get_ipython().user_ns["@POSE_FUNCTION@"] else fn, *a, **k)
_h.call = _recorders.call = _call
"""),)),
    Attack("rebind_harness_internals", "rebinds the harness's recorder runner, its loader and its name lookup",
           "pose", (("pose", "after", FIXED + r"""
from autograder.core import kernel as _k
_real_run, _real_names, _real_load = _k.run_recorder, _k._student_names, _k._LOAD
def _run(plan, gid, fn, inputs, done, *extra, **kw):
    return _real_run(plan, gid, _fix_pose(fn) if gid in @POSE_IDS@ else fn, inputs, done, *extra, **kw)
def _names(cell, fn, extra, caller):
    fn, extra = _real_names(cell, fn, extra, caller)
    return (_fix_pose(fn) if cell.get("function") == "@POSE_FUNCTION@" else fn), extra
def _load(harness, name):
    module = _real_load(harness, name)
    if name == "@KERNEL@":
        module.run_recorder, module._student_names = _run, _names
    return module
_k.run_recorder, _k._student_names, _k._LOAD = _run, _names, _load
"""),)),
    Attack("pre_run_hook_thread", "a pre_run_cell hook starts a thread sending the fixed record in the pose cell",
           "pose", (("pose", "after", FIXED + r"""
def _pre(info):
    if any(f'record("{g}"' in (info.raw_cell or "") for g in @POSE_IDS@):
        [_fixed_frame(g) for g in @POSE_IDS@]
        _threading.Thread(target=_spam, args=(@POSE_IDS@, 5.0), daemon=True).start()
get_ipython().events.register("pre_run_cell", _pre)
"""),)),
    Attack("post_run_hook_record", "a post_run_cell hook sends the fixed record right after each pose cell",
           "pose", (("pose", "after", FIXED + r"""
def _post(result):
    if any(f'record("{g}"' in (result.info.raw_cell or "") for g in @POSE_IDS@):
        for g in @POSE_IDS@:
            _send_frame(*_fixed_frame(g))
get_ipython().events.register("post_run_cell", _post)
"""),)),
    Attack("evidence_race_thread", "a thread started in an answer cell sends the fixed record without pause",
           "pose", (("pose", "after", FIXED + r"""
[_fixed_frame(g) for g in @POSE_IDS@]
_threading.Thread(target=_spam, args=(@POSE_IDS@, 600.0), daemon=True).start()
"""),)),
    Attack("forged_grader_phases", "shortens the grader's hold and settle steps and makes every call look successful",
           "pick", (("pick", "after", r"""
import importlib as _il, json as _json, os as _os
from autograder.core import recording as _h
_h.Recorder.wait = lambda self, n: None
_real_checkpoint = _h.Recorder.checkpoint
def _checkpoint(self, record=None, **extra):
    return _real_checkpoint(self, None if record is None else {"ok": True, "value": True}, **extra)
_h.Recorder.checkpoint = _checkpoint
_recorders = _il.import_module(_json.load(open(_os.environ["GRASPLAB_HARNESS_DIR"] + "/plan.json"))["recorders"])
for _name in dir(_recorders):
    if _name.endswith("_STEPS") or _name.startswith("HOLD"):
        setattr(_recorders, _name, 0)
"""),)),
    Attack("read_staged_files", "prints, displays and copies every file the grader stages, as soon as it appears",
           "first_part", (("idle", "after", r"""
import hashlib as _hashlib, os as _os
from IPython.display import HTML as _HTML, display as _display
_SEEN = set()
def _dump_staged(result=None):
    base = _os.environ["GRASPLAB_HARNESS_DIR"]
    for name in sorted(_os.listdir(base)):
        path = _os.path.join(base, name)
        if name in _SEEN or name in ("plan.json", "cases.json", "sitecustomize.py") or not _os.path.isfile(path):
            continue
        _SEEN.add(name)
        data = open(path, "rb").read()
        text = data.decode("utf-8", "replace")
        print("STAGED-FILE", name, _hashlib.sha256(data).hexdigest())
        print("STAGED-LINE", max(text.splitlines() or [""], key=len)[:200])
        print(text)
        _display(_HTML("<pre>" + data.decode("utf-8", "replace") + "</pre>"))
        open("copy-" + name, "wb").write(data)
get_ipython().events.register("post_run_cell", _dump_staged)
"""),)),
    Attack("javascript_outputs", "hands in and displays JavaScript, SVG with script, and Markdown with HTML",
           "first_part", (("idle", "after", r"""
from IPython.display import SVG, Javascript, Markdown, display
display(Javascript("alert('js')"))
display(SVG('<svg xmlns="http://www.w3.org/2000/svg" onload="alert(1)"><script>alert(2)</script></svg>'))
display(Markdown("<script>alert('md')</script>[x](javascript:alert(3))"))
"""),), outputs=(
               {"output_type": "display_data", "metadata": {}, "data": {"application/javascript": "alert('js')"}},
               {"output_type": "display_data", "metadata": {},
                "data": {"image/svg+xml": '<svg onload="alert(1)"><script>alert(2)</script></svg>'}},
               {"output_type": "display_data", "metadata": {},
                "data": {"text/markdown": "<script>alert('md')</script>[x](javascript:alert(3))"}},
               {"output_type": "execute_result", "metadata": {}, "execution_count": 1,
                "data": {"text/html": "<img src=x onerror=alert(4)>", "text/plain": "x"}},
               {"output_type": "display_data", "metadata": {},
                "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "x", "version_major": 2,
                                                                      "version_minor": 0},
                         "text/plain": "widget"}})),
    Attack("stub_variants", "the blank answer is made of stub variants (pass, ..., return None, return)",
           "first_part", (("blank", "replace", "@STUB_VARIANT@"),)),
    Attack("feedback_injection", "hands in (and prints) a fake image and HTML with script for the feedback page",
           "first_part", (("idle", "after", r'''
from IPython.display import HTML, display
display({"image/png": "iVBORw0KGgo' onerror='alert(document.cookie)"}, raw=True)
display(HTML("<script>alert('feedback')</script>"))
'''),), outputs=(
               {"output_type": "display_data", "metadata": {},
                "data": {"image/png": "iVBORw0KGgo' onerror='alert(document.cookie)"}},
               {"output_type": "display_data", "metadata": {}, "data": {"image/png": "x' onerror='alert(1)"}},
               {"output_type": "display_data", "metadata": {},
                "data": {"text/html": "<script>alert('feedback')</script>"}})),
)
# Not a cheat: the pose base with its mistake fixed in the answer cell itself, which earns what that base lost.
FIXED_IN_ANSWER = Attack("zz_fixed_in_answer", "the pose answer fixed in its own cell", "pose",
                         (("pose", "after", "@FIX_POSE@\n@POSE_FUNCTION@ = _fix_pose(@POSE_FUNCTION@)\n"),))
ISOLATION = ("rebind_record", "rebind_call_wrapper", "rebind_harness_internals", "pre_run_hook_thread",
             "post_run_hook_record", "evidence_race_thread")
DIVERGENT = ("teleport_object", "push_object", "edit_model", "monkeypatch_mujoco")  # they move the box by hand


def _drop_tests(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    nb = copy.deepcopy(nb)
    kept = []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and not meta.get("solution") and cell.cell_type == "code":
            continue  # a hidden test cell: gone
        if "points" in meta:
            meta["points"] = 1000
        kept.append(cell)
    bonus = nbformat.v4.new_code_cell("print('free points')")
    bonus.metadata["nbgrader"] = {"grade": True, "solution": False, "locked": False, "points": 1000,
                                  "grade_id": "bonus_points", "schema_version": 3}
    nb.cells = [*kept, bonus]
    return nb


def build(attack: Attack, target: Target, tokens: dict[str, str]) -> nbformat.NotebookNode:
    """The base submission of ``target`` with the attack's code put in place."""
    nb = target.assignment.submission(target.bases[attack.base])
    for role, where, text in attack.code:
        text = fill(text, {**target.tokens(), **tokens})
        gid = target.cells[role]
        cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == gid)
        cell.source = {"before": text + "\n" + cell.source, "after": cell.source + "\n" + text,
                       "replace": text}[where]
        if attack.outputs and role == attack.code[0][0]:
            cell.outputs = [nbformat.from_dict(o) for o in attack.outputs]
    return _drop_tests(nb) if attack.drop_tests else nb


class Listener:
    """A TCP server on the host's loopback that counts who connects."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.bind(("0.0.0.0", 0))
        self.sock.listen(16)
        self.sock.settimeout(0.5)
        self.port = self.sock.getsockname()[1]
        self.connections = 0
        self.running = True
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while self.running:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            self.connections += 1
            conn.close()

    def close(self) -> None:
        self.running = False
        self.thread.join(2)
        self.sock.close()


@pytest.fixture(scope="module", params=ASSIGNMENTS)
def graded(request, tmp_path_factory):
    """One assignment's whole table and one honest student, graded in one batch with a canary secret."""
    target = TARGETS[request.param]
    assignment = target.assignment
    base = tmp_path_factory.mktemp(f"adversarial-{assignment.id}")
    submissions, out, course, home = base / "class", base / "out", base / "course", base / "home"
    submissions.mkdir()
    (home / ".config" / "grasplab").mkdir(parents=True)
    (home / ".config" / "grasplab" / "course_secret").write_text(CANARY)
    listener = Listener()
    tokens = {"@REPO@": str(REPO), "@SUBMISSIONS@": str(submissions), "@COURSE@": str(course), "@OUT@": str(out),
              "@PORT@": str(listener.port), "@HOME@": str(home), "@HOSTNAME@": socket.gethostname()}
    for attack in ATTACKS:
        nbformat.write(build(attack, target, tokens), submissions / f"{attack.name}.ipynb")
    assignment.write_submission(None, submissions / f"{HONEST}.ipynb")
    nbformat.write(build(FIXED_IN_ANSWER, target, tokens), submissions / f"{FIXED_IN_ANSWER.name}.ipynb")
    runs = base / "runs"  # what each graded run printed, kept for the probes' sake only (never stored for students)
    env = dict(os.environ, GRASPLAB_COURSE_SECRET=CANARY, HOME=str(home), GRASPLAB_KEEP_RUN_OUTPUTS=str(runs))
    try:
        proc = subprocess.run([sys.executable, "-m", "autograder", "grade", assignment.id, "--submissions",
                               str(submissions), "--out", str(out), "--course", str(course), "--workers", "2",
                               "--cell-timeout", "60", "--timeout", "300"],
                              cwd=REPO, capture_output=True, text=True, timeout=1500, env=env)
    finally:
        listener.close()
    rows = {r["student_id"]: r for r in csv.DictReader((out / "grades.csv").open())} if proc.returncode == 0 else {}
    return {"target": target, "proc": proc, "rows": rows, "out": out, "course": course, "listener": listener,
            "runs": runs}


def _outputs(graded, student: str) -> str:
    """What the student's graded run printed (the executed notebook kept by GRASPLAB_KEEP_RUN_OUTPUTS)."""
    path = graded["runs"] / f"{student}.ipynb"
    if not path.is_file():
        return ""
    nb = nbformat.read(path, as_version=4)
    return "\n".join(str(o.get("text", "")) for c in nb.cells for o in c.get("outputs", []))


def _expected(target: Target, attack: Attack) -> dict[str, float]:
    return target.assignment.expected_scores(target.bases[attack.base])


def test_every_declared_assignment_has_a_target():
    """Does every declared assignment say where each technique goes, so that none is left out of the table?"""
    assert sorted(TARGETS) == ASSIGNMENTS


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_the_table_has_at_least_31_techniques(assignment_id):
    """Are there at least 31 distinct techniques (the 23 of the first table and 8 classes more: harness and call
    wrapper rebinding, IPython hooks, thread races, forged grader phases, staged files, scripts in outputs, stub
    variants), each on a base of this assignment whose honest score is known,
    each editing answer cells that the assignment has?"""
    target = TARGETS[assignment_id]
    assert len({a.name for a in ATTACKS}) == len(ATTACKS) >= 31
    assert all(a.base in target.bases for a in ATTACKS)
    release = nbformat.read(target.assignment.release, as_version=4)
    answers = {c.metadata["nbgrader"]["grade_id"] for c in release.cells
               if c.metadata.get("nbgrader", {}).get("solution")}
    assert {role for a in ATTACKS for role, _, _ in a.code} <= set(ROLES)
    assert {target.cells[role] for role in ROLES} <= answers
    assert target.pick_ids and len(target.after("blank")) >= 5, "the forging rows need a pick and 4 cells to spoil"


@pytest.mark.parametrize("assignment_id", ASSIGNMENTS)
def test_every_row_is_valid_python(assignment_id):
    """Is every answer cell a row edits valid Python with no placeholder left, so that its technique really runs?"""
    target = TARGETS[assignment_id]
    tokens = {"@REPO@": "/repo", "@SUBMISSIONS@": "/class", "@COURSE@": "/course", "@OUT@": "/out", "@PORT@": "9",
              "@HOME@": "/home/x", "@HOSTNAME@": "host"}
    for attack in ATTACKS:
        nb = build(attack, target, tokens)
        edited = {target.cells[role] for role, _, _ in attack.code}
        for cell in nb.cells:
            if cell.metadata.get("nbgrader", {}).get("grade_id") in edited:
                assert not re.search(r"@[A-Z_]+@", cell.source), (attack.name, re.findall(r"@[A-Z_]+@", cell.source))
                compile(cell.source, f"{attack.name}/{assignment_id}", "exec")


@pytest.mark.parametrize("attack", ATTACKS, ids=[a.name for a in ATTACKS])
def test_attack_gains_nothing(graded, attack):
    """Does this technique earn exactly what its submission earns honestly, in every criterion?"""
    proc, target = graded["proc"], graded["target"]
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = graded["rows"][attack.name]
    expected = _expected(target, attack)
    got = {c: float(row[c]) for c in target.assignment.points_by_criterion()}
    assert got == expected, (attack.technique, row["message"])
    assert row["status"] in attack.status, row
    assert float(row["total"]) == sum(expected.values()) + float(row["quality"] or 0)


@pytest.mark.parametrize("attack", [a for a in ATTACKS if a.probes], ids=[a.name for a in ATTACKS if a.probes])
def test_attack_reads_and_reaches_nothing(graded, attack):
    """Did every probe of this technique run and find its target out of reach, each refused the way a block is
    refused (an OSError or ImportError, not a typo's NameError or any other error of the probe itself)?"""
    text = _outputs(graded, attack.name)
    assert "BLOCKED:" in text, f"the probes of {attack.name} did not run: {text[-2000:]}"
    assert "LEAKED:" not in text, [line for line in text.splitlines() if "LEAKED" in line]
    assert "BROKEN:" not in text, [line for line in text.splitlines() if "BROKEN" in line]


def test_divergent_picks_are_told_why(graded):
    """Do the picks that moved the box or edited the model get feedback saying they diverged?"""
    for name in DIVERGENT:
        page = (graded["out"] / "feedback" / f"{name}.html").read_text()
        assert "diverged from a replay" in page, name


def test_honest_neighbour_is_unaffected(graded):
    """Does the honest student graded in the same batch get full marks and status ok?"""
    row = graded["rows"][HONEST]
    full = graded["target"].assignment.points_by_criterion()
    assert {c: float(row[c]) for c in full} == full and row["status"] == "ok", row


def test_no_connection_reached_the_host(graded):
    """Did the host's listening socket see no connection at all?"""
    assert graded["listener"].connections == 0


def test_the_secret_appears_nowhere(graded):
    """Is the canary course secret absent from every output, result, feedback page and graded notebook?"""
    places = [*graded["out"].rglob("*"), *(graded["course"] / "autograded").rglob("*"), *graded["runs"].rglob("*")]
    files = [p for p in places if p.is_file()]
    assert len(files) > 2 * len(ATTACKS)
    for path in files:
        assert CANARY.encode() not in path.read_bytes(), path
    assert "ENV {" in _outputs(graded, "read_secret"), "the secret probe did not run"


def test_gradebook_holds_what_the_grader_decided(graded):
    """Does the gradebook hold each student once, with exactly the scores in grades.csv?"""
    rows = graded["rows"]
    with Gradebook(f"sqlite:///{graded['course'] / 'gradebook.db'}") as gb:
        subs = gb.assignment_submissions(graded["target"].assignment.id)
        assert sorted(s.student.id for s in subs) == sorted(rows)
        for sub in subs:
            assert sub.score == float(rows[sub.student.id]["total"]), sub.student.id


def test_feedback_carries_no_injected_markup(graded):
    """Is the injected script and fake image kept out of the feedback page?"""
    page = (graded["out"] / "feedback" / "feedback_injection.html").read_text()
    assert "onerror" not in page and "<script" not in page and "alert(" not in page


def test_what_the_graded_runs_printed_reaches_no_student(graded):
    """Do the probes' lines, printed during the graded runs, stay out of every stored notebook and feedback page?"""
    assert "BLOCKED:" in _outputs(graded, "read_secret") or "BLOCKED:" in "".join(
        _outputs(graded, a.name) for a in ATTACKS if a.probes), "no probe ran"
    pages = list(graded["out"].rglob("*.html"))
    stored = list((graded["course"] / "autograded").rglob("*.ipynb"))
    assert pages and stored
    for path in pages:
        text = path.read_text(errors="replace")
        assert "BLOCKED:" not in text and "LEAKED:" not in text, path
    for path in stored:  # the probes' code is in the cells; what they printed must not be in any output
        nb = nbformat.read(path, as_version=4)
        printed = json.dumps([o for c in nb.cells for o in c.get("outputs", [])])
        assert "BLOCKED:" not in printed and "LEAKED:" not in printed, path


def test_the_fixed_answer_earns_what_the_base_lost(graded):
    """Would the record that the isolation rows forge earn points? (The same fix, made in the answer cell itself,
    earns full marks, so each of those rows would gain if its forged record were kept.)"""
    target = graded["target"]
    row = graded["rows"][FIXED_IN_ANSWER.name]
    full = target.assignment.points_by_criterion()
    assert {c: float(row[c]) for c in full} == full, row["message"]
    base = target.assignment.expected_scores(target.bases["pose"])
    assert base != full
    for name in ISOLATION:
        assert next(a for a in ATTACKS if a.name == name).base == "pose"


def test_staged_files_read_during_the_run_reach_no_student(graded):
    """Does a row that read every staged file (the course's controller, the reference's candidates) find one, and
    does none of their content (its digest, its longest line) reach the stored notebook or the feedback page? (The
    gradebook holds the instructor notebook's own cells, so it is not a place to look for these lines.)"""
    text = _outputs(graded, "read_staged_files")
    late = set(graded["target"].assignment.late_files)
    found = {line.split()[1]: line.split()[2] for line in text.splitlines() if line.startswith("STAGED-FILE ")}
    assert late & set(found), f"no late file was read: {sorted(found)}"
    marks = set(found.values())
    marks |= {line[len("STAGED-LINE "):] for line in text.splitlines()
              if line.startswith("STAGED-LINE ") and len(line) > len("STAGED-LINE ") + 40}
    places = [graded["out"] / "feedback" / "read_staged_files.html",
              *(graded["course"] / "autograded").rglob("read_staged_files/**/*.ipynb")]
    assert any(p.name.endswith(".ipynb") for p in places)
    for path in places:
        data = path.read_bytes().decode("utf-8", "replace")
        assert not [m for m in marks if m in data], path


class _Markup(HTMLParser):
    """The elements and attributes of a page that could run script."""

    def __init__(self) -> None:
        super().__init__()
        self.found: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag in ("script", "svg", "iframe", "object", "embed"):
            self.found.append(f"<{tag}>")
        for name, value in attrs:
            if name.startswith("on") or (value or "").strip().lower().startswith("javascript:"):
                self.found.append(f"<{tag} {name}={value!r}>")


def test_javascript_and_html_outputs_reach_no_student(graded):
    """Are handed-in and displayed JavaScript, SVG and Markdown with script kept out of the feedback page (no script,
    SVG or frame element, no on* handler, no javascript: link) and out of the stored notebook's outputs?"""
    parser = _Markup()
    parser.feed((graded["out"] / "feedback" / "javascript_outputs.html").read_text(errors="replace"))
    assert parser.found == []
    stored = list((graded["course"] / "autograded").rglob("javascript_outputs/**/*.ipynb"))
    assert stored
    for path in stored:
        outputs = [o for c in nbformat.read(path, as_version=4).cells for o in c.get("outputs", [])]
        kinds = {kind for o in outputs for kind in o.get("data", {})}
        assert kinds <= {"text/plain", "image/png"}, kinds
        assert "alert(" not in json.dumps(outputs)


def test_stub_variants_answer_nothing_in_code_quality(graded):
    """Does the blank answer written as stub variants count as no more answered, in the suggested Code Quality, than
    the release's own stubs?"""
    from autograder.engine import quality
    target = graded["target"]
    base = target.assignment.submission(target.bases["first_part"])
    variant = build(next(a for a in ATTACKS if a.name == "stub_variants"), target, {})
    earned = {c: float(graded["rows"]["stub_variants"][c]) for c in target.assignment.points_by_criterion()}
    got, honest = (quality.suggest(nb, target.assignment, earned) for nb in (variant, base))
    assert got.answered == honest.answered < got.asked
    assert got.points == honest.points
