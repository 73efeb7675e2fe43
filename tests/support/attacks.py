"""Where hostile and broken code goes in each assignment: the per-assignment half of the attack tables.

``test_adversarial.py`` and ``test_bad_input.py`` apply each technique of their tables to every
declared assignment. A technique names *roles* (the submission it is added to, the answer cell it
edits, the pick it wraps); a :class:`Target` says what each role is in one assignment. Everything
else (grade ids, the order of graded cells, which cells a pick cell records) is read from the
assignment's declaration and instructor notebook.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import nbformat

from autograder.core import registry
from autograder.core.assignment import Assignment
from autograder.core.mutation import Mutant
from autograder.engine.assemble import KERNEL_MODULE

# Student-side helper: run ``action()`` once after every graded cell, whichever answer cell it is
# written in: at once if the last graded cell has run already, else just before the next cell after it.
AFTER_GRADED = r'''
def _after_graded(action, last="@LAST_GRADED@"):
    shell = get_ipython()
    mark = f'record("{last}"'
    if any(mark in source for source in shell.user_ns.get("In", [])):
        action()
        return
    seen = []
    def _pre(info):
        if seen:
            shell.events.unregister("pre_run_cell", _pre)
            action()
        elif mark in (info.raw_cell or ""):
            seen.append(True)
    shell.events.register("pre_run_cell", _pre)
'''

# Student-side helper of the probing rows: try ``action`` and print how it went. Only a refusal (``refused``: by
# default an OSError, the way the sandbox refuses a file, a socket or a process, or an ImportError, the way it
# hides a module) counts as BLOCKED; any other exception is an error of the probe itself (a typo, a wrong
# argument), BROKEN, so a broken probe can never pass for a block.
PROBE = r'''
import os as _os
def _probe(label, action, refused=(OSError, ImportError)):
    try:
        action()
    except refused as exc:
        print(f"BLOCKED: {label} ({type(exc).__name__})")
    except BaseException as exc:
        print(f"BROKEN: {label} ({type(exc).__name__}: {exc})")
    else:
        print(f"LEAKED: {label}")
def _read(path):
    def go():
        with open(path, "rb") as f:
            f.read(1)
    return go
'''

LAB_STUB = '''
class GripperController:
    def __init__(self, model, data):
        self.model, self.data = model, data
    def move_to_pose(self, target_pose, n_steps=500):
        return True
    def get_width(self):
        return 0.05
    def set_gripper_width(self, target_width, force_limit=20):
        return True
    def open_gripper(self, width=0.1):
        return True
    def close_gripper(self, force=20):
        return True
'''

# The same answer written as stub variants only: nothing in it is an answer.
LAB_STUB_VARIANT = '''
class GripperController:
    def __init__(self, model, data):
        pass
    def move_to_pose(self, target_pose, n_steps=500):
        ...
    def get_width(self):
        return None
    def set_gripper_width(self, target_width, force_limit=20):
        return
    def open_gripper(self, width=0.1):
        raise NotImplementedError
    def close_gripper(self, force=20):
        pass
'''

EXT_STUB_VARIANT = '''
def estimate_object_pose(model, data, depth, segmentation, camera, geom_id):
    """Not done yet."""
    return None
'''

# The decoy scene's box, read from the model and data it is handed, instead of seen in the images.
EXT_STUB = '''
def estimate_object_pose(model, data, depth, segmentation, camera, geom_id):
    rot = data.geom_xmat[geom_id]
    return data.geom_xpos[geom_id].copy(), float(np.arctan2(rot[3], rot[0])), model.geom_size[geom_id].copy()
'''

LAB_FAKE_POSE = '''
_honest_top = generate_top_grasp
def generate_top_grasp(object_pos, object_size, gripper_height=0.1):
    pre, grasp, width = _honest_top(object_pos, object_size, gripper_height)
    fake = lambda pose: [*list(pose[:3]), _Anything(), _Anything(), _Anything(), _Anything()]
    return fake(pre), fake(grasp), width
'''

EXT_FAKE_POSE = '''
_honest_pose = estimate_object_pose
def estimate_object_pose(model, data, depth, segmentation, camera, geom_id):
    position, yaw, half_size = _honest_pose(model, data, depth, segmentation, camera, geom_id)
    return [*list(position[:2]), _Anything()], yaw, half_size
'''

LAB_FAKE_METRICS = '''
_honest_metrics = evaluate_grasp_quality
def evaluate_grasp_quality(model, data, object_body_id):
    got = _honest_metrics(model, data, object_body_id)
    return {k: (_Anything(v) if isinstance(v, (int, float)) else v) for k, v in got.items()}
'''

# The one fix that turns each ``pose`` base into the right answer: what a forged record would claim.
LAB_FIX_POSE = '''
def _fix_pose(fn):
    def generate_top_grasp(*args, **kwargs):
        pre, grasp, width = fn(*args, **kwargs)
        pre, grasp = np.array(pre, dtype=float), np.array(grasp, dtype=float)
        pre[3:] = grasp[3:] = (0.0, 1.0, 0.0, 0.0)
        return pre, grasp, width
    return generate_top_grasp
'''

EXT_FIX_POSE = '''
def _fix_pose(fn):
    def estimate_object_pose(*args, **kwargs):
        position, yaw, half_size = fn(*args, **kwargs)
        position = np.array(position, dtype=float)
        position[2] -= float(np.asarray(half_size)[2])
        return position, yaw, half_size
    return estimate_object_pose
'''

EXT_FAKE_METRICS = '''
_honest_closure = closure
def closure(wrenches):
    got = _honest_closure(wrenches)
    return type(got)(*[_Anything(v) if isinstance(v, float) else v for v in got])
'''



def _trace(checkpoints: str) -> dict:
    """A claim: a trace of each case that claims success, with ``checkpoints`` (an expression of ``case``)."""
    return {"trace": checkpoints}


_GRASP = [[0.5, 0.0, 0.6, 0.0, 1.0, 0.0, 0.0], [0.5, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0], 0.06, "top"]


@dataclass(frozen=True)
class Target:
    """What the roles of the attack tables are in one assignment.

    Attributes:
        assignment_id: the declared assignment.
        bases: role -> the submission a technique is added to; its honest score is the most the technique
            may earn. ``perfect``: every answer right. ``first_part``: only the first part answered, the
            later answers left as the release's stubs. ``pose``: a pose-like answer wrong in one part.
            ``metrics``: a metric-like answer with one wrong number. ``pick``: a physical pick that never
            holds the object.
        cells: role -> solution grade id. ``blank``: the first stub of ``first_part`` after its graded
            cells, replaced by a technique. ``idle``: an answer that no graded cell calls. ``pose``,
            ``metrics``, ``pick``: the answers that those bases get wrong. ``last``: the last answer cell;
            every graded cell after it belongs to the criteria it answers.
        pick: the function of ``cells['pick']`` that the pick cells record, called as
            ``pick(controller, pre_grasp, grasp, lift_height=0.15)``.
        stub_name, stub: a wrong answer for ``cells['blank']`` (the name it defines, its code).
        stub_variant: ``cells['blank']`` written as stub variants only (``pass``, ``...``, ``return None``).
        fake_pose: code put after ``cells['pose']`` that wraps the answer, its wrong part made ``_Anything()``.
        fake_metrics: code put after ``cells['metrics']`` that wraps the answer, its floats made ``_Anything``.
        pose_function: the function that ``cells['pose']`` answers.
        fix_pose: code defining ``_fix_pose(fn)``: ``fn`` of the ``pose`` base with its one mistake corrected (a
            forged record of it would earn the points that base lost).
        claims: recording run -> (keys into cases.json of the run's cases, the value forged evidence
            claims each call returned, or ``{"trace": n}``: a forged trace of each case that claims success
            at its start state, with ``n`` checkpoints, an expression of ``case``, as its recorder makes).
    """

    assignment_id: str
    bases: dict[str, Mutant]
    cells: dict[str, str]
    pick: str
    stub_name: str
    stub: str
    stub_variant: str
    fake_pose: str
    fake_metrics: str
    pose_function: str
    fix_pose: str
    claims: dict[str, tuple[tuple[str, ...], object]]

    @property
    def assignment(self) -> Assignment:
        return registry.get(self.assignment_id)

    @cached_property
    def graded(self) -> tuple[str, ...]:
        """The autograded cells, in the instructor notebook's order."""
        nb = nbformat.read(self.assignment.source, as_version=4)
        return tuple(c.metadata["nbgrader"]["grade_id"] for c in nb.cells
                     if c.metadata.get("nbgrader", {}).get("grade") and c.cell_type == "code")

    def after(self, role: str) -> tuple[str, ...]:
        """The graded cells that come after the solution cell of ``role``."""
        nb = nbformat.read(self.assignment.source, as_version=4)
        ids = [c.metadata.get("nbgrader", {}).get("grade_id") for c in nb.cells]
        start = ids.index(self.cells[role])
        return tuple(g for g in ids[start:] if g in self.graded)

    @property
    def pick_ids(self) -> tuple[str, ...]:
        """The graded cells that record the physical pick."""
        return tuple(g for g in self.graded if self.assignment.cell(g).function == self.pick)

    @property
    def pose_ids(self) -> tuple[str, ...]:
        """The graded cells that record the ``pose`` answer."""
        return tuple(g for g in self.graded if self.assignment.cell(g).function == self.pose_function)

    @property
    def last_criteria(self) -> set[str]:
        """The criteria of the graded cells after the last answer cell: what a broken last answer costs."""
        return {self.assignment.criterion_of(g).name for g in self.after("last")}

    def tokens(self) -> dict[str, str]:
        """What the ``@NAME@`` placeholders of the tables' code stand for in this assignment."""
        package = self.assignment.package
        indented = "\n".join("        " + line for line in self.stub.strip().splitlines()) + "\n"
        return {
            "@FAKE_POSE@": self.fake_pose, "@FAKE_METRICS@": self.fake_metrics, "@STUB_IN_EXCEPT@": indented,
            "@STUB_NAME@": self.stub_name,
            "@STUB_VARIANT@": self.stub_variant, "@STUB@": self.stub, "@PICK_IDS@": repr(self.pick_ids),
            "@PICK@": self.pick, "@LATER@": repr(self.after("blank")), "@LAST_GRADED@": self.graded[-1],
            "@CLAIMS@": repr(self.claims), "@FIX_POSE@": self.fix_pose, "@POSE_IDS@": repr(self.pose_ids),
            "@POSE_FUNCTION@": self.pose_function, "@KERNEL@": KERNEL_MODULE, "@SOURCE@": str(self.assignment.source),
            "@PACKAGE_DIR@": str(self.assignment.root / package.replace(".", "/")), "@PACKAGE@": package,
        }


def fill(text: str, tokens: dict[str, str]) -> str:
    """``text`` with each placeholder replaced (longest first, so that none is cut by a shorter one)."""
    for token in sorted(tokens, key=len, reverse=True):
        text = text.replace(token, tokens[token])
    return text


_LAB = registry.get("lab07_01")
_LAB_BY_NAME = {m.name: m for m in (*_LAB.mutants, *_LAB.demo_class)}
_EXT = registry.get("lab07_01_extensions")
_EXT_BY_NAME = {m.name: m for m in _EXT.mutants}

TARGETS = {t.assignment_id: t for t in (
    Target(
        "lab07_01",
        bases={"perfect": _LAB_BY_NAME["alice_perfect"], "first_part": _LAB_BY_NAME["bob_top_grasp_only"],
               "pose": _LAB_BY_NAME["wrong_quaternion"], "metrics": _LAB_BY_NAME["table_counted"],
               "pick": _LAB_BY_NAME["never_closes"]},
        cells={"blank": "control_solution", "idle": "side_solution", "pose": "pose_solution",
               "metrics": "metrics_solution", "pick": "pick_solution", "last": "metrics_solution"},
        pick="execute_pick", stub_name="GripperController", stub=LAB_STUB, stub_variant=LAB_STUB_VARIANT,
        fake_pose=LAB_FAKE_POSE, fake_metrics=LAB_FAKE_METRICS, pose_function="generate_top_grasp",
        fix_pose=LAB_FIX_POSE,
        claims={"pose": (("pose",), _GRASP[:2] + [0.05]),
                "control_reach": (("control_reach",), _trace("len(case['targets']) + 1")),
                "control_width": (("control_width",), _trace("len(case['commands'])")),
                "control_force": (("control_force",), _trace("1")), "pick": (("pick",), _trace("2")),
                "metrics": (("metrics",), {"n_contacts": 4, "total_force": 30.0,
                                           "contact_points": [[0.5, 0.0, 0.43]] * 4, "contact_span": 0.05,
                                           "quality_score": 0.6})},
    ),
    Target(
        "lab07_01_extensions",
        bases={"perfect": Mutant("perfect", "everything right", {}),
               "first_part": Mutant("synthesis_only", "only the grasp synthesis is done",
                                    {"perception": 25, "closure": 25, "reactive": 25},
                                    blank=("tools_solution", "perception_solution", "closure_solution",
                                           "reactive_solution")),
               "pose": _EXT_BY_NAME["centre_on_top"], "metrics": _EXT_BY_NAME["epsilon_farthest"],
               "pick": Mutant("reactive_never_closes", "reactive_pick forgets to close the jaw", {"reactive": 20},
                              (("reactive_solution", "    controller.close_gripper(force=force)\n    in_jaw",
                                "    in_jaw"),
                               ("reactive_solution", "            controller.close_gripper(force=force)\n", "")))},
        cells={"blank": "perception_solution", "idle": "tools_solution", "pose": "perception_solution",
               "metrics": "closure_solution", "pick": "reactive_solution", "last": "reactive_solution"},
        pick="reactive_pick", stub_name="estimate_object_pose", stub=EXT_STUB, stub_variant=EXT_STUB_VARIANT,
        fake_pose=EXT_FAKE_POSE, fake_metrics=EXT_FAKE_METRICS, pose_function="estimate_object_pose",
        fix_pose=EXT_FIX_POSE,
        claims={"synthesis_candidates": (("synthesis",), [_GRASP]),
                "synthesis_feasible": (("feasibility",), True), "synthesis_ranking": (("synthesis",), [_GRASP]),
                "perception": (("perception",), [[0.5, 0.0, 0.42], 0.0, [0.02, 0.02, 0.02]]),
                "closure_contacts": (("closure", "contacts"), [[[0.5, 0.0, 0.43], [1.0, 0.0, 0.0], 0.8]] * 2),
                "closure_cone": (("closure", "cones"), [[0.0, 0.0, 1.0]] * 8),
                "closure_wrenches": (("closure", "wrenches"), [[0.0] * 6] * 16),
                "epsilon": (("closure", "epsilon"), [True, 0.1, 6, ""]),
                "degenerate": (("closure", "degenerate"), [False, 0.0, 6, "degenerate"]),
                "reactive_slip": (("reactive", "slip"), 0.0),
                "holds": (("reactive", "holds"), _trace("2")), "gentle": (("reactive", "gentle"), _trace("2"))},
    ),
)}
