"""The suggested Code Quality score: its signals, its rubric and where it is written."""

from __future__ import annotations

import ast
import copy
import inspect
import json
import re
import subprocess
import sys
from pathlib import Path
from unittest.mock import MagicMock

import nbformat
import pytest
from nbgrader.api import Gradebook

from autograder.assignments.lab07_01 import reference
from autograder.core import registry
from autograder.core.mutation import apply_edits
from autograder.engine import course, gradebook, quality, report
from helpers import REPO

LAB = registry.get("lab07_01")
SUBMISSIONS = LAB.demo_dir
TEMPLATE = nbformat.read(LAB.release, as_version=4)  # the release says which cells are answers


def _nearest_half(value: float) -> float:
    """``value`` to the nearest half point, a quarter rounding up, worked out in decimal (not by the code under
    test; test_oracles.py pins quality.round_half itself)."""
    from decimal import ROUND_HALF_UP, Decimal

    return float((Decimal(repr(value)) * 2).quantize(Decimal(1), rounding=ROUND_HALF_UP) / 2)


def _with(cell_id: str, edit) -> nbformat.NotebookNode:
    """The reference submission with answer cell ``cell_id``'s source passed through ``edit``."""
    nb = copy.deepcopy(REFERENCE)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == cell_id)
    cell.source = edit(cell.source)
    return nb


def _docstring_of(function) -> str:
    """The lines of ``function``'s docstring as its source writes them, closing quotes and newline included."""
    source = inspect.getsource(function)
    start = source.index('    """')
    return source[start:source.index('"""\n', start + 7) + 4]


def _replace(old: str, new: str):
    return lambda source: apply_edits(source, old, new, "quality test")


def _long_function(n_lines: int) -> str:
    """A documented, ruff-clean function of ``n_lines`` distinct code lines."""
    body = "".join(f"    total += {i} * scale\n" for i in range(1, n_lines - 1))
    head = '\n\ndef long_sum(scale):\n    """Sum of many multiples of scale."""\n    total = 0.0\n'
    return f"{head}{body}    return total\n"


REFERENCE = LAB.submission(None)
ASKED = len(quality.measure(None, TEMPLATE).asked)  # the release's stubs
DUPLICATED = '''

def gripper_bodies_of(model):
    """Ids of gripper_base and every body below it."""
    gripper_root = model.body("gripper_base").id
    gripper_bodies = set()
    for body in range(model.nbody):
        b = body
        while b > 0 and b != gripper_root:
            b = model.body_parentid[b]
        if b == gripper_root:
            gripper_bodies.add(body)
    return gripper_bodies
'''

# One mutant per signal: (answer cell, edit, rubric part that loses, points lost, words the comment must hold)
SIGNALS = {
    "missing_docstring": ("pick_solution", _replace(
        _docstring_of(reference.execute_pick), ""), "documented", 1.0,
        "`execute_pick` (pick_solution line 1) has no docstring"),
    "long_function": ("pick_solution", lambda s: s + _long_function(120), "modular", 3.0,
                      "`long_sum` (pick_solution line 36), has 120 code lines"),
    "duplicated_block": ("metrics_solution", lambda s: s + DUPLICATED, "modular", 1.0,
                         "8 code lines at metrics_solution line 68 repeat metrics_solution line 22"),
    "unused_import": ("pick_solution", lambda s: "import os\n" + s, "clean", 1.0,
                      "`os` imported but unused (F401)"),
    "unused_variable": ("pick_solution", _replace("    start_z = float(", "    spare = 1\n    start_z = float("),
                        "clean", 1.0, "Local variable `spare` is assigned to but never used (F841)"),
    "commented_out_code": ("pick_solution", _replace("    controller.close_gripper(force=30)\n",
                                                     "    controller.close_gripper(force=30)\n"
                                                     "    # controller.close_gripper(force=10)\n"),
                           "clean", 1.0, "Found commented-out code (ERA001)"),
    "style_finding": ("pick_solution", _replace("    if not controller.move_to_pose(grasp, n_steps=300):",
                                                "    if controller.move_to_pose(grasp, n_steps=300) == False:"),
                      "clean", 0.5, "(E712)"),
    "unused_redefinition": ("side_solution", lambda s: s + '\n\ndef twice():\n    """Once."""\n    return 1\n\n\n'
                            'def twice():\n    """Twice."""\n    return 2\n', "clean", 1.0,
                            "side_solution line 41: Redefinition of unused `twice` from side_solution line 36: "
                            "`twice` redefined here (F811)"),
    "line_of_121_characters": ("side_solution", lambda s: s + "\n\nSHORT = '" + "x" * 110 + "'\nLONG = '" + "x" * 112
                               + "'\n", "clean", 0.5, "side_solution line 37: Line too long (121 > 120) (E501)"),
}


def test_reference_solution_scores_full_marks():
    """Does the reference solution get the full 10, with nothing deducted in any part?"""
    suggestion = quality.suggest(REFERENCE, LAB)
    assert suggestion.points == 10 and suggestion.deductions == (), suggestion.comment
    assert suggestion.answered == suggestion.asked == ASKED >= 11
    assert quality.suggested_points(suggestion.comment) == 10


@pytest.mark.parametrize("nb", [nbformat.read(LAB.release, as_version=4), None], ids=["blank_release", "nothing"])
def test_blank_release_and_no_notebook_score_zero(nb):
    """Does the untouched release (docstrings but no code), or no notebook at all, score 0 and say why?"""
    suggestion = quality.suggest(nb, LAB)
    assert suggestion.points == 0 and suggestion.answered == 0
    assert f"Answered 0 of {ASKED} functions" in suggestion.comment and "execute_pick" in suggestion.comment


@pytest.mark.parametrize("assignment", registry.all_assignments(), ids=lambda a: a.id)
def test_the_release_template_decides_what_is_asked(assignment):
    """Is each assignment's reference full marks against its own release, with every one of that release's stubs
    answered, while another assignment's notebook answers only the stubs whose functions it happens to define
    (the extensions' Part 0 holds the main lab's GripperController), never all of them?"""
    suggestion = quality.suggest(assignment.submission(None), assignment)
    asked = quality.measure(None, nbformat.read(assignment.release, as_version=4)).asked
    assert suggestion.points == 10 and suggestion.answered == suggestion.asked == len(asked) > 0, suggestion.comment
    for other in registry.all_assignments():
        if other.id != assignment.id:
            foreign = quality.suggest(other.submission(None), assignment)
            assert foreign.answered < foreign.asked == len(asked) and foreign.points < 10, foreign.comment
            assert f"Answered {foreign.answered} of {len(asked)} functions" in foreign.comment


def test_one_answered_function_scores_low():
    """Does a submission that answers only the top grasp get a low score, scaled by what it answered?"""
    nb = nbformat.read(SUBMISSIONS / "bob_top_grasp_only.ipynb", as_version=4)
    suggestion = quality.suggest(nb, LAB)
    assert suggestion.answered == 1 and suggestion.points == _nearest_half(10 / ASKED) <= 1, suggestion.comment
    assert f"scaled by 1/{ASKED}" in suggestion.comment


@pytest.mark.parametrize("name", SIGNALS)
def test_each_signal_costs_its_points_and_is_explained(name):
    """Does each kind of bad code lower its own rubric part by its cost, and does the comment say where?"""
    cell, edit, part, cost, words = SIGNALS[name]
    suggestion = quality.suggest(_with(cell, edit), LAB)
    assert suggestion.points == 10 - cost, suggestion.comment
    assert suggestion.parts[part] == quality.PARTS[part] - cost
    assert all(v == quality.PARTS[p] for p, v in suggestion.parts.items() if p != part), suggestion.parts
    assert words in suggestion.comment, suggestion.comment
    assert f"{part.capitalize()} {quality.PARTS[part] - cost:g}/{quality.PARTS[part]:g}" in suggestion.comment


@pytest.mark.parametrize(("lines", "cost"), [(50, 0), (51, 1), (75, 1), (76, 2), (100, 2), (101, 3), (200, 3)])
def test_longest_function_costs_one_point_per_25_lines_past_50(lines, cost):
    """Is a function of up to 50 code lines free (no deduction listed), and does each further 25 lines cost one more
    point, up to the part's 3?"""
    suggestion = quality.suggest(_with("pick_solution", lambda s: s + _long_function(lines)), LAB)
    assert suggestion.parts["modular"] == 3 - cost, suggestion.comment
    reason = (f"the longest function, `long_sum` (pick_solution line 36), has {lines} code lines (up to 50 are free, "
              "1 point off beyond that and 1 more per 25 lines)")
    assert suggestion.deductions == ((quality.Deduction("modular", cost, reason),) if cost else ())


def test_a_part_never_goes_below_zero():
    """Do five undocumented functions take the 3 documented points, and no more?"""
    extra = "".join(f"\n\ndef helper_{i}(x):\n    return x + {i}\n" for i in range(5))
    suggestion = quality.suggest(_with("side_solution", lambda s: s + extra), LAB)
    assert suggestion.parts["documented"] == 0 and suggestion.points == 7, suggestion.comment
    assert "and 0 more" not in suggestion.comment and "helper_4" in suggestion.comment


def test_noqa_comments_do_not_hide_findings():
    """Is an unused import still deducted when the student silences it with '# noqa'?"""
    suggestion = quality.suggest(_with("pick_solution", lambda s: "import os  # noqa: F401\n" + s), LAB)
    assert suggestion.parts["clean"] == 3 and "(F401)" in suggestion.comment, suggestion.comment
    suggestion = quality.suggest(_with("pick_solution", lambda s: "# ruff: noqa\nimport os\n" + s), LAB)
    assert "`os` imported but unused (F401)" in suggestion.comment, suggestion.comment


def test_a_cell_that_does_not_parse_costs_clean_points_and_its_functions():
    """Does an answer cell with a syntax error cost 2 clean points and count its functions as unanswered?"""
    suggestion = quality.suggest(_with("side_solution", lambda s: s + "\ndef broken(:\n"), LAB)
    assert suggestion.parts == {"documented": 3, "modular": 3, "clean": 2}, suggestion.comment
    assert suggestion.answered == ASKED - 1 and suggestion.points == _nearest_half(8 * (ASKED - 1) / ASKED)
    assert "side_solution is not valid Python (line 35" in suggestion.comment
    assert "still stubs or missing: `generate_side_grasp`" in suggestion.comment


def test_the_projects_ruff_configuration_does_not_leak_in():
    """Are unsorted imports (isort, which this repository's ruff config selects) left alone in answers?"""
    imports = ('import sys\nimport json\n\n\ndef dumps_argv():\n    """argv as JSON."""\n'
               "    return json.dumps(sys.argv)\n")
    suggestion = quality.suggest(_with("side_solution", lambda s: s + "\n\n" + imports), LAB)
    assert suggestion.points == 10, suggestion.comment
    own = subprocess.run([sys.executable, "-m", "ruff", "check", "--stdin-filename", "answer.py", "-"], cwd=REPO,
                         input=imports, capture_output=True, text=True)
    assert "I001" in own.stdout, "the repository's own config should flag the unsorted imports, or this test is moot"


def test_imports_are_used_across_cells():
    """Is an import in one answer cell that another answer cell uses not called unused?"""
    use = '\n\ndef tilt(angle):\n    """Cosine of angle (rad)."""\n    return math.cos(angle)\n'
    nb = _with("pose_solution", lambda s: "import math\n" + s)
    side = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "side_solution")
    side.source += use
    assert quality.suggest(nb, LAB).points == 10


def test_a_huge_cell_is_not_measured_and_costs_like_one_that_does_not_parse():
    """Is an answer cell of more than MAX_CELL_CHARS left unmeasured, costing 2 clean points and its functions?"""
    filler = "\n# padding" * (quality.MAX_CELL_CHARS // 10 + 1)
    suggestion = quality.suggest(_with("side_solution", lambda s: s + filler), LAB)
    assert suggestion.parts["clean"] == 2 and suggestion.answered == ASKED - 1, suggestion.comment
    assert f"side_solution is longer than {quality.MAX_CELL_CHARS} characters" in suggestion.comment


def test_marker_is_read_back_only_from_suggestions():
    """Is the suggested score read back from a suggestion's comment, and from no other comment?"""
    unused_import = quality.suggest(_with("pick_solution", SIGNALS["unused_import"][1]), LAB)
    assert quality.suggested_points(unused_import.comment) == 9
    assert quality.suggested_points("Nice work; 9 / 10 from me") is None
    assert quality.suggested_points(None) is None


# -- Code Quality is earned, not given -------------------------------------------------------

FULL = LAB.points_by_criterion()  # every autograded criterion at full points
STUB_VARIANTS = {
    "pass": "pass",
    "ellipsis": "...",
    "return_none": "return None",
    "bare_return": "return",
    "bare_raise": "raise",
    "raise_with_message": 'raise NotImplementedError("not yet")',
    "raise_the_class": "raise NotImplementedError",
    "raise_not_implemented": "raise NotImplemented",
    "raise_by_attribute": "raise builtins.NotImplementedError()",
    "docstring_alone": "",  # the docstring and the release's '# YOUR CODE HERE' comment stay, nothing else
    "mixed": '"""TODO: write it."""\npass  # for now\n...\nreturn None\nraise NotImplementedError()',
}


def _release_with(body: str) -> nbformat.NotebookNode:
    """The release with every ``raise NotImplementedError()`` replaced by ``body``, at the same indentation."""
    nb = copy.deepcopy(TEMPLATE)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.source = re.sub(r"^( *)raise NotImplementedError\(\)$",
                                 lambda m: "\n".join(m.group(1) + line for line in body.split("\n")) if body else "",
                                 cell.source, flags=re.MULTILINE)
    return nb


@pytest.mark.parametrize("body", STUB_VARIANTS.values(), ids=STUB_VARIANTS.keys())
@pytest.mark.parametrize("earned", [None, FULL], ids=["no_grades", "full_points"])
def test_every_stub_variant_scores_zero(body, earned):
    """Does the release with every stub body replaced by one stub variant (pass, ..., return None, return, a bare
    raise, raise NotImplementedError(...) or NotImplemented, by its name or as an attribute, a docstring alone, or a
    mix of them) score 0, with every function counted as unanswered, whatever points its criteria earned?"""
    nb = _release_with(body)
    text = "\n".join(c.source for c in nb.cells)
    assert all(f"    {line}\n" in text for line in body.split("\n") if line), "the variant was put in"
    suggestion = quality.suggest(nb, LAB, earned=earned)
    assert suggestion.points == 0 and suggestion.answered == 0 and suggestion.asked == ASKED, suggestion.comment
    assert f"Answered 0 of {ASKED} functions; still stubs or missing: " in suggestion.comment
    assert all(f"`{name}`" in suggestion.comment for name in quality.measure(None, TEMPLATE).asked)


@pytest.mark.parametrize("body", ["return 0", 'raise ValueError("no box here")', "raise errors[0]", "x = 1\nreturn x"])
def test_a_body_that_does_something_is_no_stub(body):
    """Is a body that is none of the stub variants (it returns a value, raises another error, or computes) counted as
    written, so that only the points its criterion earned can still count it out?"""
    nb = _release_with(body)
    assert quality.suggest(nb, LAB).answered == ASKED
    nothing = dict.fromkeys(FULL, 0.0)
    assert quality.suggest(nb, LAB, earned=nothing).answered == 2, \
        "only the side grasp and required_grip_force carry no points"


def test_a_release_whose_stubs_return_none_suggests_zero():
    """Is the blank release with every 'raise NotImplementedError()' replaced by 'return None' (measured earlier: 10
    out of 10) suggested 0, with or without the points per criterion?"""
    nb = _release_with("return None")
    assert quality.suggest(nb, LAB).points == 0
    assert quality.suggest(nb, LAB, earned=FULL).points == 0


@pytest.mark.parametrize("criterion", [c.name for c in LAB.auto_criteria])
def test_a_real_body_whose_criterion_earned_nothing_is_unanswered(criterion):
    """When one criterion earned 0 autograded points, do exactly the functions the release asks for in that
    criterion's answer cell count as unanswered (real bodies though they are), named in the comment?"""
    asked_in = quality.measure(None, TEMPLATE).asked_in
    theirs = [name for name, cell in asked_in.items() if cell.startswith(f"{criterion}_")]
    suggestion = quality.suggest(REFERENCE, LAB, earned=dict(FULL, **{criterion: 0.0}))
    assert theirs and suggestion.answered == ASKED - len(theirs), suggestion.comment
    assert suggestion.points == _nearest_half(10 * (ASKED - len(theirs)) / ASKED)
    assert "written, but their criterion earned no autograded point: " in suggestion.comment
    assert all(f"`{name}` ({criterion})" in suggestion.comment for name in theirs), suggestion.comment


def test_a_function_belongs_to_the_criterion_the_release_asks_it_in():
    """Is execute_pick still a Pick Execution function when the student defines it in side_solution, whose prefix
    carries no points, so that moving it there does not dodge the rule?"""
    pick = _with("pick_solution", lambda s: "")
    side = next(c for c in pick.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "side_solution")
    side.source += "\n\n" + next(c.source for c in REFERENCE.cells
                                 if c.metadata.get("nbgrader", {}).get("grade_id") == "pick_solution")
    assert quality.suggest(pick, LAB, earned=FULL).answered == ASKED
    moved = quality.suggest(pick, LAB, earned=dict(FULL, pick=0.0))
    assert moved.answered == ASKED - 1 and "`execute_pick` (pick)" in moved.comment, moved.comment


@pytest.mark.parametrize(("cell", "function"), [("side_solution", "generate_side_grasp"),
                                              ("slip_solution", "required_grip_force")])
def test_a_function_that_carries_no_points_counts_when_it_is_no_stub(cell, function):
    """With no autograded point earned anywhere, does a function whose answer cell has no criterion of its own (the
    side grasp, the slip exercise's grip force) still count as answered when it is written, and not when it is a stub
    variant?"""
    nothing = dict.fromkeys(FULL, 0.0)
    suggestion = quality.suggest(REFERENCE, LAB, earned=nothing)
    assert suggestion.answered == 2 and f"`{function}`" not in suggestion.comment, suggestion.comment
    stubbed = _with(cell, lambda s: s.split("    ### BEGIN SOLUTION")[0] + "    pass\n")
    assert quality.suggest(stubbed, LAB, earned=nothing).answered == 1


def test_the_reference_with_full_points_suggests_what_it_did():
    """Does the reference, every criterion at full points, still get 10 with all functions answered and the very
    comment it gets without grades?"""
    graded, ungraded = quality.suggest(REFERENCE, LAB, earned=FULL), quality.suggest(REFERENCE, LAB)
    assert graded == ungraded and graded.points == 10 and graded.answered == ASKED, graded.comment


def test_the_batch_grader_suggests_with_the_points_of_its_own_grading(tmp_path, monkeypatch):
    """Does the batch grader hand quality.suggest the points its grading gave each criterion, so that a real
    execute_pick whose pick checks all failed is not counted as answered?"""
    from autograder.core.verdict import Verdict
    from autograder.engine import batch
    from autograder.engine.worker import summarize

    offered = []
    monkeypatch.setattr(gradebook, "Gradebook", MagicMock())
    monkeypatch.setattr(gradebook, "record_quality", lambda root, a, student, s: offered.append(s) or
                        gradebook.QualityGrade(s.points, s.comment, s.points, False))
    verdicts = {gid: Verdict(gid, not gid.startswith("pick_"), "dropped the box") for gid in LAB.cell_points()}
    result = summarize(LAB, "sam", "ok", "", verdicts)
    assert result["criteria"]["pick"] == 0
    stored = batch._finish(LAB, tmp_path / "out", tmp_path / "course", {"result": result, "notebook": None}, REFERENCE)
    (suggestion,) = offered
    assert suggestion.answered == ASKED - 1 and "`execute_pick` (pick)" in suggestion.comment, suggestion.comment
    assert stored["quality"]["points"] == _nearest_half(10 * (ASKED - 1) / ASKED)


# -- word for word: what is measured, and what the comment says -------------------------------

PREAMBLE = ("Suggested Code Quality: {} / 10 (measured by the autograder on your answer cells; your instructor "
            "reviews it and may change it).\n\n")
NOTHING_TO_DEDUCT = ("- Documented 3/3: nothing to deduct.\n- Modular 3/3: nothing to deduct.\n"
                     "- Clean 4/4: nothing to deduct.")
SOLUTION_IDS = ("pose_solution", "control_solution", "pick_solution", "metrics_solution", "side_solution",
                "slip_solution")
ASKED_NAMES = ("generate_top_grasp", "GripperController.get_width", "GripperController.step_fingers",
               "GripperController.set_gripper_width", "GripperController.open_gripper",
               "GripperController.close_gripper", "GripperController.pose_error", "GripperController.move_to_pose",
               "execute_pick", "evaluate_grasp_quality", "generate_side_grasp", "required_grip_force")
INSTALL = " (install it with: python -m pip install ruff)"


def _cell(nb: nbformat.NotebookNode, grade_id: str) -> nbformat.NotebookNode:
    """The cell of ``nb`` whose nbgrader grade id is ``grade_id``."""
    return next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id)


def _answering(**sources: str) -> nbformat.NotebookNode:
    """The reference submission with each answer cell named by its grade id holding the source given instead."""
    nb = copy.deepcopy(REFERENCE)
    for grade_id, source in sources.items():
        _cell(nb, grade_id).source = source
    return nb


def _padded(source: str, total: int) -> str:
    """``source`` followed by comment lines ('#'), ``total`` characters in all."""
    rest = total - len(source) - 1
    padded = source + "\n" + "#\n" * (rest // 2) + "#" * (rest % 2)
    assert len(padded) == total
    return padded


def _fn(name: str, cell: str = "side_solution", line: int = 1, code_lines: int = 2, documented: bool = True,
        stub: bool = False, is_class: bool = False) -> quality.Function:
    """A function, method or class as measure() would find it (it needs a docstring unless it is a stub)."""
    return quality.Function(name, cell, line, code_lines, documented, not stub, stub, is_class)


def _signals(functions=(), findings=(), duplicates=(), unparsed=(), asked=(), **rest) -> quality.Signals:
    """Signals written by hand, for score() alone."""
    return quality.Signals(tuple(functions), tuple(findings), tuple(duplicates), tuple(unparsed), tuple(asked), **rest)


def _duplicates(*sources: str, size: int | None = None) -> tuple[quality.Duplicate, ...]:
    """The repeated blocks of answer cells cell_1, cell_2, ... holding ``sources`` (the default block size unless
    ``size`` is given)."""
    parsed = [(a, ast.parse(a.source)) for a in (quality.Answer(f"cell_{k}", s) for k, s in enumerate(sources, 1))]
    return quality.duplicates(parsed) if size is None else quality.duplicates(parsed, size)


def _fake_ruff(monkeypatch, returncode: int = 1, stdout: str = "[]", stderr: str = "") -> list:
    """Make subprocess.run answer as ruff would with these; each call is recorded as (command, keywords, the text of
    the file it checks)."""
    calls = []

    def run(command, **kwargs):
        calls.append((command, kwargs, Path(command[-1]).read_text(encoding="utf-8")))
        return subprocess.CompletedProcess(command, returncode, stdout, stderr)

    monkeypatch.setattr(subprocess, "run", run)
    return calls


def test_the_comment_on_the_reference_word_for_word():
    """Is the reference's comment exactly the score line, a blank line, 'nothing to deduct' for each part and the
    count of answered functions, with no word about ruff?"""
    comment = quality.suggest(REFERENCE, LAB).comment
    assert comment == PREAMBLE.format(10) + NOTHING_TO_DEDUCT + "\n- Answered 12 of 12 functions."


def test_the_comment_on_nothing_handed_in_word_for_word():
    """With nothing handed in, does the comment name every function the release asks for, in the release's order,
    and say that the parts' 10 points are scaled by 0/12; does the release ask for them in the cells it does?"""
    signals = quality.measure(None, TEMPLATE)
    assert signals.asked == ASKED_NAMES and signals.functions == signals.findings == signals.unparsed == ()
    assert signals.asked_in == {"generate_top_grasp": "pose_solution",
                                **dict.fromkeys(ASKED_NAMES[1:8], "control_solution"),
                                "execute_pick": "pick_solution", "evaluate_grasp_quality": "metrics_solution",
                                "generate_side_grasp": "side_solution", "required_grip_force": "slip_solution"}
    named = ", ".join(f"`{name}`" for name in ASKED_NAMES)
    assert quality.score(signals).comment == PREAMBLE.format(0) + NOTHING_TO_DEDUCT + (
        f"\n- Answered 0 of 12 functions; still stubs or missing: {named}. The parts' 10 points are scaled by 0/12.")


def test_missing_and_unearned_functions_are_named_word_for_word():
    """With execute_pick gone and the control criterion at 0 points, does the comment name the missing function, then
    each control method with its criterion, in the release's order, and scale the 10 points by 4/12 (3.5)?"""
    suggestion = quality.suggest(_answering(pick_solution=""), LAB, earned=dict(FULL, control=0.0))
    methods = ", ".join(f"`{name}` (control)" for name in ASKED_NAMES[1:8])
    assert suggestion.comment == PREAMBLE.format(3.5) + NOTHING_TO_DEDUCT + (
        "\n- Answered 4 of 12 functions; still stubs or missing: `execute_pick`; written, but their criterion earned "
        f"no autograded point: {methods}. The parts' 10 points are scaled by 4/12.")
    assert (suggestion.points, suggestion.answered, suggestion.asked) == (3.5, 4, 12)


def test_a_comment_names_six_deductions_per_part_and_counts_the_others():
    """Does each part's line give its first six deductions word for word ('1 point', '0.5 points', '2 points' off),
    a seventh and later only as 'and N more like these'; and is the longest function the real function (no class,
    no stub) with the most code lines, its cost capped at the part's 3 points?"""
    functions = [_fn("short", "pose_solution", code_lines=3),
                 _fn("Gripper", "control_solution", code_lines=300, is_class=True),
                 _fn("stubbed", "control_solution", line=40, code_lines=90, stub=True),
                 _fn("long_sum", "pick_solution", line=36, code_lines=200),
                 *(_fn(f"helper_{k}", line=10 * k + 1, documented=False) for k in range(7))]
    duplicates = [quality.Duplicate("metrics_solution", 30 + 10 * k, 6, "metrics_solution", 10) for k in range(5)]
    findings = [quality.Finding("pick_solution", 3, "F401", "`os` imported but unused"),
                quality.Finding("pick_solution", 4, "E712", "Avoid equality comparisons to `False`")]
    unparsed = [("slip_solution", "is not valid Python (line 2: invalid syntax)")]
    suggestion = quality.score(_signals(functions, findings, duplicates, unparsed))
    undocumented = [f"    - 1 point off: function `helper_{k}` (side_solution line {10 * k + 1}) has no docstring"
                    for k in range(6)]
    repeats = [f"    - 1 point off: 6 code lines at metrics_solution line {30 + 10 * k} repeat metrics_solution "
               "line 10; make them one function" for k in range(5)]
    assert suggestion.comment == PREAMBLE.format(0.5) + "\n".join([
        "- Documented 0/3:", *undocumented, "    - and 1 more like these",
        "- Modular 0/3:", "    - 3 points off: the longest function, `long_sum` (pick_solution line 36), has 200 code "
        "lines (up to 50 are free, 1 point off beyond that and 1 more per 25 lines)", *repeats,
        "- Clean 0.5/4:", "    - 2 points off: slip_solution is not valid Python (line 2: invalid syntax)",
        "    - 1 point off: pick_solution line 3: `os` imported but unused (F401)",
        "    - 0.5 points off: pick_solution line 4: Avoid equality comparisons to `False` (E712)"])
    assert suggestion.points == 0.5 and suggestion.parts == {"documented": 0, "modular": 0, "clean": 0.5}


def test_without_asked_functions_the_parts_are_the_score():
    """When the release asks for no function, are the parts' points the score, unscaled, with no 'Answered' line?"""
    suggestion = quality.score(_signals(), earned=quality.Earned(LAB, {"pose": 0.0}))
    assert (suggestion.points, suggestion.answered, suggestion.asked) == (10, 0, 0)
    assert suggestion.comment == PREAMBLE.format(10) + NOTHING_TO_DEDUCT


@pytest.mark.parametrize(("points", "answered"), [(25.0, 1), (1.0, 1), (0.99, 0), (0.0, 0)])
def test_a_criterion_must_earn_one_point_for_its_functions_to_count(points, answered):
    """Does a written function count as answered when its criterion earned at least EARNED_MIN (1) autograded point,
    exactly 1 included, and not when it earned 0.99 or nothing?"""
    signals = _signals([_fn("execute_pick", "pick_solution")], asked=["execute_pick"],
                       asked_in={"execute_pick": "pick_solution"})
    assert quality.score(signals, quality.Earned(LAB, {"pose": 20.0, "pick": points})).answered == answered


def test_an_asked_function_placed_in_no_cell_carries_no_points():
    """Is a written function that the signals place in no answer cell (no asked_in entry) counted as answered whatever
    the criteria earned, like a function whose cell carries no points?"""
    signals = _signals([_fn("helper")], asked=["helper"])
    earned = quality.Earned(LAB, {"pose": 0.0})
    assert signals.unearned(earned) == () and quality.score(signals, earned).answered == 1


def test_a_cell_belongs_to_the_criterion_the_rubric_gives_its_grade_id():
    """Is an answer cell's criterion the one the assignment's rubric gives its grade id (the first whose name and '_'
    begin it), and None when no criterion's does, when its criterion is graded by hand, or when the points earned
    do not name it?"""
    earned = quality.Earned(LAB, FULL)
    assert earned.criterion("pick_extra_solution") == "pick" and earned.criterion("pose_solution") == "pose"
    assert earned.criterion("picking_solution") is earned.criterion("side_solution") is None
    assert earned.criterion("quality_solution") is None and LAB.criterion_of("quality_solution").manual
    assert quality.Earned(LAB, {"pose": 1.0}).criterion("pick_solution") is None


@pytest.mark.parametrize(("value", "rounded"), [(0.0, 0.0), (0.24, 0.0), (0.25, 0.5), (0.74, 0.5), (0.75, 1.0),
                                                (3.3333, 3.5), (9.76, 10.0), (10.0, 10.0)])
def test_the_score_is_rounded_to_the_nearest_half_point(value, rounded):
    """Is the score rounded to the nearest half point, a quarter exactly rounding up (0.25 -> 0.5, 0.75 -> 1) and
    anything below it down (0.24 -> 0, 0.74 -> 0.5)?"""
    assert quality.round_half(value) == rounded


def test_the_answer_cells_are_the_releases_solution_cells():
    """Are the answer cells the release's nbgrader solution cells in its order (no test or read-only cell), empty when
    nothing is handed in, and is a cell without metadata, or with nbgrader metadata that is no mapping, passed by?"""
    template = copy.deepcopy(TEMPLATE)
    del template.cells[0]["metadata"]
    template.cells[1].metadata["nbgrader"] = "not a mapping"
    assert quality.answer_cells(None, template) == tuple(quality.Answer(gid, "") for gid in SOLUTION_IDS)


def test_magic_and_shell_lines_are_blanked_where_they_stand():
    """Are IPython magics and shell lines ('%', '!', indented too) blanked where they stand, so that the cell parses
    and a finding below them keeps its line number?"""
    pick = _cell(REFERENCE, "pick_solution").source
    nb = _answering(pick_solution="%matplotlib inline\n  !pip install mujoco\nimport os\n" + pick)
    assert quality.answer_cells(nb, TEMPLATE)[2] == quality.Answer("pick_solution", "\n\nimport os\n" + pick)
    assert quality.suggest(nb, LAB).deductions == (
        quality.Deduction("clean", 1.0, "pick_solution line 3: `os` imported but unused (F401)"),)


DOCSTRINGS = '''import builtins


class Gripper:
    """A gripper with a width."""

    def __init__(self, width):
        self.width = width

    def __helper(self):
        return self.width

    def close(self):
        return self.__helper()

    def stubbed(self):
        pass

    def later(self):
        raise builtins.NotImplementedError("not yet")


class Empty:
    pass


def outer(x):
    """Twice x, by a helper."""

    def inner(y):
        return 2 * y

    return inner(x)


def labelled():
    label = "not a docstring"
    return label


def fail(errors):
    """Raise the first of errors."""
    raise errors[0]
'''


def test_which_functions_methods_and_classes_need_a_docstring():
    """Does every function, method and class need a docstring except dunder methods (not '__helper'), functions nested
    in a function, and stubs (raise builtins.NotImplementedError too), a class never being a stub; and is a first
    statement that assigns a string no docstring?"""
    signals = quality.measure(_answering(side_solution=DOCSTRINGS), TEMPLATE)
    assert [(f.name, f.line, f.stub, f.needs_docstring) for f in signals.functions if f.cell == "side_solution"] == [
        ("Gripper", 4, False, True), ("Gripper.__init__", 7, False, False), ("Gripper.__helper", 10, False, True),
        ("Gripper.close", 13, False, True), ("Gripper.stubbed", 16, True, False), ("Gripper.later", 19, True, False),
        ("Empty", 23, False, True), ("outer", 27, False, True), ("outer.inner", 30, False, False),
        ("labelled", 36, False, True), ("fail", 41, False, True)]
    undocumented = ("function `Gripper.__helper` (side_solution line 10)",
                    "function `Gripper.close` (side_solution line 13)", "class `Empty` (side_solution line 23)",
                    "function `labelled` (side_solution line 36)")
    assert quality.deductions(signals) == tuple(quality.Deduction("documented", 1.0, f"{where} has no docstring")
                                                for where in undocumented)


def test_only_code_lines_of_a_body_count():
    """Does a function's size count only the code lines of its body: not its def line, blank lines, comment lines or
    a docstring of several lines, but the line right after the docstring and its last line?"""
    source = ('def counted(x):\n    """Three lines of docstring,\n    which do not count.\n    """\n'
              "    y = x + 1  # a trailing comment\n    # a comment line does not count\n\n    return y\n\n\n"
              "def bare(x):\n    y = x * 2\n    return y\n")
    signals = quality.measure(_answering(slip_solution=source), TEMPLATE)
    assert [f for f in signals.functions if f.cell == "slip_solution"] == [
        quality.Function("counted", "slip_solution", 1, 2, True, True, False),
        quality.Function("bare", "slip_solution", 11, 2, False, True, False)]


BLOCK = "a = [\n    1,\n    2,\n]\nb = a[0]\nc = a[1]\nd = b + c\n"  # 6 code lines: a bracket alone does not count
COMMENTED = "a = [  # the pair\n    1,\n    2,\n]\nb = a[0]  # first\nc = a[1]\nd = b + c  # their sum\n"


def test_a_repeated_block_of_six_code_lines_is_found_where_it_is():
    """Is a block of 6 or more code lines that repeats an earlier one found, with its cell, line and length and
    those of the copy it repeats, whatever its comments, bracket-only lines or distance (next to it, or another cell);
    and is neither a shorter block, nor lines that repeat only by overlapping, nor distinct lines, one?"""
    assert _duplicates(COMMENTED + "\n" + BLOCK) == (quality.Duplicate("cell_1", 9, 6, "cell_1", 1),)
    assert _duplicates(BLOCK, "\n\n" + BLOCK) == (quality.Duplicate("cell_2", 3, 6, "cell_1", 1),)
    assert _duplicates(BLOCK + BLOCK + "e = d\n" + BLOCK) == (quality.Duplicate("cell_1", 8, 6, "cell_1", 1),
                                                              quality.Duplicate("cell_1", 16, 6, "cell_1", 1))
    assert _duplicates("total += 1\n" * 13) == (quality.Duplicate("cell_1", 7, 7, "cell_1", 1),)
    assert _duplicates("total = 0\n" + "total += 1\n" * 7) == ()
    assert _duplicates("".join(f"x{k} = {k}\n" for k in range(13))) == ()
    assert _duplicates("b = a[0]\nc = a[1]\nd = b + c\ne = d\nf = e\n" * 2) == ()


def test_a_repeated_block_that_ends_the_answers_is_found():
    """With blocks of 2 lines, is a repeat that takes the last two code lines of the answers found, 2 lines long?"""
    assert _duplicates("p = 1\nq = 2\np = 1\nq = 2\n", size=2) == (quality.Duplicate("cell_1", 3, 2, "cell_1", 1),)


@pytest.mark.parametrize("size", [0, -1])
def test_blocks_of_no_lines_repeat_nothing(size):
    """Is no repeated block found when a block is to have no lines (size 0, or below), however the lines repeat?"""
    assert _duplicates("p = 1\nq = 2\np = 1\nq = 2\n", size=size) == ()


def test_cells_that_cannot_be_measured_are_each_listed_and_the_rest_measured():
    """Is each answer cell that cannot be measured listed with why, the oversized ones first, then those that do not
    parse in the release's order (a syntax error, an expression nested deeper than Python's parser goes), and are
    the cells after them still measured?"""
    signals = quality.measure(_answering(pose_solution="def broken(:\n", metrics_solution="x = " + "~" * 7000 + "1\n",
                                         side_solution=_padded("", 200_001)), TEMPLATE)
    assert signals.unparsed == (("side_solution", "is longer than 200000 characters, so it was not measured"),
                                ("pose_solution", "is not valid Python (line 1: invalid syntax)"),
                                ("metrics_solution", "is not valid Python (MemoryError)"))
    assert [f.name for f in signals.functions if f.cell in ("pick_solution", "slip_solution")] == [
        "execute_pick", "required_grip_force"]


@pytest.mark.parametrize(("length", "measured"), [(200_000, True), (200_001, False)])
def test_a_cell_of_200000_characters_is_measured_and_a_longer_one_not(length, measured):
    """Is an answer cell of exactly MAX_CELL_CHARS (200000) characters still measured (ruff finds its unused import),
    and one of 200001 characters neither measured nor shown to ruff?"""
    side = _cell(REFERENCE, "side_solution").source + "\nimport os"
    signals = quality.measure(_answering(side_solution=_padded(side, length)), TEMPLATE)
    too_long = [("side_solution", "is longer than 200000 characters, so it was not measured")]
    assert list(signals.unparsed) == ([] if measured else too_long)
    assert [(f.cell, f.code) for f in signals.findings] == ([("side_solution", "F401")] if measured else [])
    assert ("generate_side_grasp" in signals.written) is measured


def test_a_finding_past_the_end_belongs_to_an_oversized_last_cell(monkeypatch):
    """When the last answer cell is too long to measure (ruff sees it as a blank cell), is a finding ruff places past
    the end of the one file (as its W391, too many newlines at end of file) put at that cell, by its grade id, on the
    blank line that follows it?"""
    finding = {"code": "W391", "location": {"row": 1_000_000}, "message": "Too many newlines at end of file"}
    calls = _fake_ruff(monkeypatch, stdout=json.dumps([finding]))
    signals = quality.measure(_answering(slip_solution=_padded("", 200_001)), TEMPLATE)
    assert signals.findings == (quality.Finding("slip_solution", 2, "W391", "Too many newlines at end of file"),)
    assert calls[0][2].endswith(_cell(REFERENCE, "side_solution").source + "\n\n\n\n")  # then the blank cell


def test_ruff_checks_one_file_of_all_cells_with_the_rubrics_rules(monkeypatch):
    """Is ruff run once, kept from any configuration, with the rubric's rules, line length 120, Python 3.10 and noqa
    comments ignored, on one file that holds each answer cell followed by a blank line, its output captured as text
    and given 60 s; and not run at all on blank cells?"""
    calls = _fake_ruff(monkeypatch)
    answers = (quality.Answer("pose_solution", "x = 1"), quality.Answer("pick_solution", "import os\ny = 2\n"))
    assert quality.ruff_findings(answers) == ()
    ((command, kwargs, text),) = calls
    assert command[:-1] == [sys.executable, "-m", "ruff", "check", "--isolated", "--no-cache", "--ignore-noqa",
                            "--output-format", "json", "--select", "E,W,F,B,N,ERA", "--ignore", "F821,E402",
                            "--line-length", "120", "--target-version", "py310"]
    assert text == "x = 1\n\nimport os\ny = 2\n\n\n"
    assert {k: kwargs[k] for k in ("capture_output", "text", "timeout")} == {"capture_output": True, "text": True,
                                                                           "timeout": 60.0}
    assert quality.ruff_findings((quality.Answer("pose_solution", " \n"), quality.Answer("pick_solution", ""))) == ()
    assert len(calls) == 1


def test_ruff_findings_are_put_at_their_cells_lines(monkeypatch):
    """Is each ruff finding put at its answer cell's own line (the blank line after a cell, and a row past the end,
    belonging to the cell before), a line it names in its message too, with syntax errors (code 'invalid-syntax', or
    none) left to the 'not valid Python' deduction and a missing message read as empty; and is no output no finding?"""
    items = [{"code": "invalid-syntax", "location": {"row": 1}, "message": "Expected an expression"},
             {"code": None, "location": {"row": 2}, "message": "SyntaxError: invalid syntax"},
             {"code": "E712", "location": {"row": 3}, "message": "Avoid equality comparisons to `False`"},
             {"code": "W391", "location": {"row": 4}, "message": "Too many newlines at end of cell"},
             {"code": "F811", "location": {"row": 5}, "message": "Redefinition of unused `c` from line 3"},
             {"code": "E501", "location": {"row": 99}}]
    _fake_ruff(monkeypatch, stdout=json.dumps(items))
    answers = (quality.Answer("pose_solution", "a\nb\nc = a == False"), quality.Answer("pick_solution", "def c(): ..."))
    assert quality.ruff_findings(answers) == (
        quality.Finding("pose_solution", 3, "E712", "Avoid equality comparisons to `False`"),
        quality.Finding("pose_solution", 4, "W391", "Too many newlines at end of cell"),
        quality.Finding("pick_solution", 1, "F811", "Redefinition of unused `c` from pose_solution line 3"),
        quality.Finding("pick_solution", 2, "E501", ""))
    _fake_ruff(monkeypatch, returncode=0, stdout="")
    assert quality.ruff_findings(answers) == ()


def test_a_non_ascii_answer_is_checked_where_the_locale_is_not_utf8(monkeypatch):
    """On a machine whose locale encoding cannot write every character (ASCII here; cp1252 on many Windows
    machines), is an answer with a non-ASCII comment still handed to ruff as UTF-8 and its finding placed, rather
    than failing to be written?"""
    import io

    def locale_is_ascii(encoding, stacklevel=2):
        return "ascii" if encoding is None else encoding

    monkeypatch.setattr(io, "text_encoding", locale_is_ascii)
    answers = (quality.Answer("pose_solution", "# width \u2264 8.5 cm, \u00e9cart\nimport os\n"),)
    assert [(f.cell, f.line, f.code) for f in quality.ruff_findings(answers)] == [("pose_solution", 2, "F401")]


def test_ruff_that_fails_is_reported_with_the_end_of_what_it_said(monkeypatch):
    """When ruff exits with neither 0 nor 1, is RuffFailed raised with its exit code, the last 2000 characters it wrote
    to stderr and how to install it; and does the comment then say so, counting no ruff findings?"""
    _fake_ruff(monkeypatch, returncode=2, stderr="  " + "e" * 2500 + "boom  \n")
    with pytest.raises(quality.RuffFailed) as failed:
        quality.ruff_findings((quality.Answer("pose_solution", "x = 1"),))
    assert str(failed.value) == "ruff exited 2: " + "e" * 1996 + "boom" + INSTALL
    _fake_ruff(monkeypatch, returncode=2, stderr="error: unexpected argument\n")
    signals = quality.measure(REFERENCE, TEMPLATE)
    assert signals.findings == () and signals.ruff_error == "ruff exited 2: error: unexpected argument" + INSTALL
    assert quality.score(signals).comment == PREAMBLE.format(10) + NOTHING_TO_DEDUCT + (
        f"\n- ruff could not check these cells (ruff exited 2: error: unexpected argument{INSTALL}), so Clean counts "
        "no ruff findings.\n- Answered 12 of 12 functions.")


def test_ruff_that_hangs_is_given_up_after_60_seconds(monkeypatch):
    """When ruff runs past its time limit, does measure go on without its findings and say that it took over 60 s?"""
    def run(command, **kwargs):
        raise subprocess.TimeoutExpired(command, kwargs["timeout"])

    monkeypatch.setattr(subprocess, "run", run)
    signals = quality.measure(REFERENCE, TEMPLATE)
    assert signals.findings == () and signals.ruff_error == "ruff took longer than 60 s"


# -- the gradebook ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def course_root(tmp_path_factory):
    """A scratch course with the assignment generated (runs nbgrader generate_assignment)."""
    root = tmp_path_factory.mktemp("quality-course") / "course"
    gradebook.ensure_assignment(root, LAB)
    return root


def _db(root):
    return Gradebook(gradebook.db_url(root))


def _set_by_hand(root, student: str, points: float) -> None:
    """What formgrader does when an instructor saves a Code Quality score."""
    with _db(root) as gb:
        grade = gb.find_grade("quality_code", LAB.notebook_id, LAB.id, student)
        grade.manual_score = points
        grade.needs_manual_grade = False
        gb.db.commit()


@pytest.mark.slow
def test_suggestion_is_the_manual_score_and_comment_in_formgrader(course_root):
    """Is the suggestion stored as quality_code's manual score and comment, and does it reach grades.csv?"""
    gradebook.record(course_root, LAB, "ann", {"pose_position": 7.0}, None)
    suggestion = quality.suggest(_with("pick_solution", SIGNALS["unused_import"][1]), LAB)
    standing = gradebook.record_quality(course_root, LAB, "ann", suggestion)
    assert (standing.points, standing.kept) == (9.0, False)
    with _db(course_root) as gb:
        grade = gb.find_grade("quality_code", LAB.notebook_id, LAB.id, "ann")
        comment = gb.find_comment("quality_code", LAB.notebook_id, LAB.id, "ann")
        assert grade.manual_score == 9.0 and grade.needs_manual_grade, "flagged for the instructor's review"
        assert comment.manual_comment == suggestion.comment
    scores = course.scores(course_root, LAB)
    assert scores["ann"].quality == 9.0
    csv = report.write_csv(LAB, scores.values(), course_root / "grades.csv").read_text().splitlines()
    assert "ann,7,0,0,0,9,16" in csv
    assert "ann" in report.table(LAB, scores.values()) and " 9 " in report.table(LAB, scores.values()).splitlines()[-1]


@pytest.mark.slow
def test_a_score_changed_by_hand_is_kept(course_root):
    """When an instructor changed the suggested score, does a new suggestion leave their score alone?"""
    gradebook.record(course_root, LAB, "bea", {}, None)
    gradebook.record_quality(course_root, LAB, "bea", quality.suggest(REFERENCE, LAB))
    _set_by_hand(course_root, "bea", 6.0)
    standing = gradebook.record_quality(course_root, LAB, "bea", quality.suggest(None, LAB))
    assert standing.kept and standing.points == 6.0 and standing.suggested == 0.0
    assert course.scores(course_root, LAB)["bea"].quality == 6.0


@pytest.mark.slow
def test_an_unchanged_suggestion_is_replaced_by_the_new_one(course_root):
    """When the score in the gradebook is still the last suggestion, does a regrade replace it?"""
    gradebook.record(course_root, LAB, "cat", {}, None)
    gradebook.record_quality(course_root, LAB, "cat", quality.suggest(REFERENCE, LAB))
    standing = gradebook.record_quality(course_root, LAB, "cat", quality.suggest(None, LAB))
    assert not standing.kept and standing.points == 0.0
    assert course.scores(course_root, LAB)["cat"].quality == 0.0


@pytest.mark.slow
def test_a_score_graded_by_hand_before_any_suggestion_is_kept(course_root):
    """Is a Code Quality score an instructor entered before the first suggestion kept, comment and all?"""
    gradebook.record(course_root, LAB, "dan", {}, None)
    _set_by_hand(course_root, "dan", 8.0)
    standing = gradebook.record_quality(course_root, LAB, "dan", quality.suggest(REFERENCE, LAB))
    assert standing.kept and standing.points == 8.0
    with _db(course_root) as gb:
        assert gb.find_comment("quality_code", LAB.notebook_id, LAB.id, "dan").manual_comment is None


def test_suggest_quality_command_refuses_an_assignment_without_code_quality(tmp_path):
    """Does 'python -m autograder suggest-quality' refuse, exit 2 and say why, for an assignment whose rubric has no
    hand-graded Code Quality cell?"""
    (without,) = [a for a in registry.all_assignments() if a.quality_cell is None]
    proc = subprocess.run([sys.executable, "-m", "autograder", "suggest-quality", without.id,
                           "--course", str(tmp_path / "course")], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, (proc.stdout, proc.stderr[-3000:])
    assert f"{without.id} has no hand-graded Code Quality cell" in proc.stderr and not proc.stdout
    assert not (tmp_path / "course").exists(), "no gradebook is made for an assignment it refuses"


@pytest.mark.slow
def test_suggest_quality_command_after_plain_autograde(course_root):
    """Does 'python -m autograder suggest-quality' score each submitted notebook, keeping hand-set scores?"""
    course.submit(course_root, "eve", SUBMISSIONS / "carol_never_converges.ipynb", LAB)
    course.submit(course_root, "fay", SUBMISSIONS / "alice_perfect.ipynb", LAB)
    for student in ("eve", "fay"):  # as if autograde had given every check its points: each criterion earned some
        gradebook.record(course_root, LAB, student, LAB.cell_points(), None)
    _set_by_hand(course_root, "fay", 6.0)
    proc = subprocess.run([sys.executable, "-m", "autograder", "suggest-quality", "lab07_01",
                           "--course", str(course_root)], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "eve: Code Quality suggested 9 / 10\n" in proc.stdout, proc.stdout
    assert "fay: Code Quality suggested 10 / 10 (kept the instructor's 6)" in proc.stdout, proc.stdout
    scores = course.scores(course_root, LAB)
    assert (scores["eve"].quality, scores["fay"].quality) == (9.0, 6.0)


@pytest.mark.slow
def test_suggest_quality_takes_each_criterions_points_from_the_gradebook(course_root):
    """After autograde, does 'suggest-quality' read each criterion's points from the gradebook, so that a perfect
    notebook whose pick checks earned nothing there has execute_pick counted as unanswered?"""
    course.submit(course_root, "gus", SUBMISSIONS / "alice_perfect.ipynb", LAB)
    gradebook.record(course_root, LAB, "gus", {g: 0.0 if g.startswith("pick_") else p
                                              for g, p in LAB.cell_points().items()}, None)
    standing = gradebook.suggest_quality(course_root, LAB)["gus"]
    assert standing.suggested == _nearest_half(10 * (ASKED - 1) / ASKED) and not standing.kept
    assert "`execute_pick` (pick)" in standing.comment, standing.comment
