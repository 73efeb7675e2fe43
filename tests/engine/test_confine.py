"""autograder.engine.confine: what a run with the course's code in reach may say, unit by unit.

The end-to-end proof (submissions that differ only in their text get the same page, through both
front ends) is in ``tests/e2e/test_confine_e2e.py``.
"""

from __future__ import annotations

import nbformat
from ipykernel.compiler import get_file_name

from autograder.core import registry
from autograder.core.verdict import Verdict
from autograder.engine import confine

LAB = registry.get("lab07_01")
EXT = registry.get("lab07_01_extensions")


def _files() -> dict[str, tuple[str, int]]:
    answer = nbformat.v4.new_code_cell("def execute_pick(c, a, b):\n    x = 1\n    raise RuntimeError('no')\n")
    answer.metadata["nbgrader"] = {"grade_id": "pick_solution", "solution": True}
    own = nbformat.v4.new_code_cell("helper = 1\n")
    own["id"] = "student-7"
    return confine.cell_files([answer, own, nbformat.v4.new_markdown_cell("text")])


def test_a_cell_is_found_by_the_file_name_ipython_gives_it():
    """Is a cell's code found by the very file name ipykernel compiles it under, with the cell's label and length?"""
    files = _files()
    answer_file = get_file_name("def execute_pick(c, a, b):\n    x = 1\n    raise RuntimeError('no')\n").split("/")[-1]
    assert files[answer_file] == ("your answer cell pick_solution", 4)
    assert files[get_file_name("helper = 1\n").split("/")[-1]] == (
        "your own cell number 8 of the notebook you handed in", 2)
    assert len(files) == 2


def test_an_error_keeps_its_builtin_type_and_its_line_only():
    """Is 'RuntimeError: <anything>' said as 'RuntimeError at line 3 of your answer cell ...', the message gone?"""
    files = _files()
    name = next(k for k, v in files.items() if v[0].startswith("your answer"))
    said = confine.error("RuntimeError: Pynff TevccreCbagebyyre", [name, 3], files)
    assert said == "RuntimeError at line 3 of your answer cell pick_solution"


def test_an_exception_of_the_students_own_class_is_not_named():
    """Is an exception whose class is not builtin said as 'an exception of your own class', whatever its name?"""
    assert confine.error("Leak_Q2xhc3MgR3JpcHBl: x", None, {}) == confine.OWN_CLASS
    assert confine.error("ValueError", None, {}) == "ValueError"
    assert confine.error("QhullError: QH6154 Qhull precision error", None, {}) == "QhullError"  # scipy's, not theirs
    assert confine.error(None, None, {}) == confine.OWN_CLASS


def test_a_line_that_is_not_a_line_of_a_known_cell_is_dropped():
    """Is a 'where' dropped when it names an unknown file, a line past the cell's end, line 0 or a non-integer?"""
    files = _files()
    name = next(iter(files))
    for where in (["123.py", 1], [name, 5], [name, 0], [name, "2"], [name, True], [name], "x"):
        assert confine.error("KeyError: k", where, files) == "KeyError", where


def test_strings_the_student_returned_become_placeholders():
    """Are strings inside returned values replaced, an empty or blank one kept empty, and the words the grading code
    names (a dict key a judge reads, the approach 'top') kept?"""
    words = confine.vocabulary(EXT)
    record = {"ok": True, "value": [{"approach": "top", "grasp": [1.0], "note": "c2VjcmV0", "why": "  "},
                                    "Pynff", 3, True, None]}
    assert confine.evidence(record, words, {}) == {
        "ok": True, "value": [{"approach": "top", "grasp": [1.0], "(key 2)": confine.TEXT, "(key 3)": ""},
                              confine.TEXT, 3, True, None]}


def test_the_vocabulary_holds_the_metric_keys_and_no_message():
    """Does the lab's vocabulary hold every key evaluate_grasp_quality must return, and no long message literal?"""
    words = confine.vocabulary(LAB)
    assert {"n_contacts", "total_force", "contact_points", "contact_span", "quality_score", "ok", "value"} <= words
    assert all(len(w) <= confine.WORD_MAX for w in words)


def test_an_error_record_loses_everything_but_its_confined_error():
    """Does a failed call record keep only ok=False and the confined error (no extra fields the student added)?"""
    record = {"ok": False, "error": "OSError: leak", "where": None, "extra": "leak"}
    assert confine.evidence(record, frozenset({"ok", "error", "extra"}), {}) == {"ok": False, "error": "OSError"}


def test_numbers_in_a_message_are_rounded_to_two_significant_digits():
    """Are the numbers of a message rounded to 2 significant digits, small whole numbers and names with digits
    (lab07_01, box_3) left alone?"""
    said = confine.message("rise 48.731 mm of 50 mm for box_3 in lab07_01; width 0.0123456 m; 123456 steps")
    assert said == "rise 49 mm of 50 mm for box_3 in lab07_01; width 0.012 m; 120000 steps"
    assert confine.message("q [-1.0, 0.0, 0.0]; tol 1e-06; -3.14159") == "q [-1.0, 0.0, 0.0]; tol 1e-06; -3.1"


def test_a_message_keeps_at_most_sixteen_numbers():
    """Are the numbers of a message past the sixteenth replaced by '…', so that one message carries a bounded number
    of bits whatever the student's code returned?"""
    said = confine.message("a list " + ", ".join(f"{k}" for k in range(1, 21)))
    assert said == "a list " + ", ".join(f"{k}" for k in range(1, 17)) + ", …, …, …, …"


def test_line_numbers_and_counts_are_kept_exactly():
    """Is a whole number under 1000 (a line, a count, a case index) kept as it is, without leading zeros, while a
    larger one or a fraction is rounded, and a number written with underscores or without a leading digit too?"""
    assert confine.message("line 123 of cell 45; 007 boxes; 4567 steps") == "line 123 of cell 45; 7 boxes; 4600 steps"
    assert confine.message("1_234_567 and .123456") == "1.2e+06 and 0.12"


def test_a_message_keeps_at_most_four_other_values():
    """Are True, False, None, quoted words and placeholders past the fourth replaced by '…' (a list of booleans the
    student returned and a judge printed cannot carry a file out)?"""
    said = confine.message("slip_speed said " + str([True, False] * 20))
    assert said == "slip_speed said [True, False, True, False, " + ", ".join(["…"] * 36) + "]"
    assert confine.message("got ['top', '+x', '(text)', None]") == "got ['top', '+x', '(text)', None]"


def test_a_message_is_cut_at_its_length_cap():
    """Is a confined message longer than 1000 characters cut there, with '…'?"""
    said = confine.message("x" * 5000)
    assert len(said) == confine.MAX_CHARS and said.endswith(" …")


def test_any_failed_record_is_confined_however_it_says_it_failed():
    """Is a record with an error and an 'ok' that is not True (0, None, missing) confined as an error record, so that
    a forged 'ok': 0 cannot carry its error list out?"""
    for ok in (0, None, "no"):
        record = {"ok": ok, "error": [True, False, "Pynff"]}
        assert confine.evidence(record, frozenset({"ok", "error"}), {}) == {"ok": False, "error": confine.OWN_CLASS}
    assert confine.evidence({"error": "KeyError: x"}, frozenset(), {}) == {"ok": False, "error": "KeyError"}


def test_evidence_nested_too_deep_is_unreadable_not_a_crash():
    """Is evidence nested 600 deep confined without a RecursionError, the part past the depth limit dropped?"""
    deep: list = []
    node = deep
    for _ in range(600):
        node.append([])
        node = node[0]
    confined = confine.evidence({"outputs": deep}, frozenset({"outputs"}), {})
    depth, node = 0, confined["outputs"]
    while isinstance(node, list) and node:
        depth, node = depth + 1, node[0]
    assert depth == confine.MAX_DEPTH and node is None


def test_a_confined_verdict_keeps_numbers_only():
    """Does a confined verdict keep its pass or fail, round its message's numbers and drop strings from measured?"""
    v = confine.verdict(Verdict("pick_lift", False, "lifted 12.345 mm", {"rise": 0.012345, "name": "x",
                                                                        "all": [1.23456, "y"]}))
    assert v == Verdict("pick_lift", False, "lifted 12 mm", {"rise": 0.012, "all": [1.2]})


def test_rounding_keeps_zero_and_non_finite_numbers():
    """Is rounding safe on 0, negative numbers and infinities?"""
    assert confine.number(0.0) == 0.0 and confine.number(-0.01234) == -0.012
    assert confine.number(float("inf")) == float("inf")


def test_the_vocabulary_takes_short_string_literals_only(tmp_path):
    """Are a source file's string literals of 1 to 40 characters (UTF-8 included) its words, and not the empty string,
    a 41-character message, a number or a name?"""
    source = tmp_path / "judges.py"
    source.write_text('A = "x"\nB = "é' + "y" * 39 + '"\nC = "' + "z" * 41 + '"\nD = ""\nE = 12\nF = b"raw"\n',
                      encoding="utf-8")
    assert confine._literals(source) == {"x", "é" + "y" * 39}


def test_cells_without_source_id_or_metadata_are_the_courses():
    """Is a code cell with no source, id or metadata named as one of the course's cells (one line long), a markdown
    cell before it skipped, and a cell id 'student-x' that holds no index not taken for the student's own?"""
    files = confine.cell_files([{"cell_type": "markdown", "source": "# text"}, {"cell_type": "code"},
                                {"cell_type": "code", "source": "y = 2\n", "id": "student-x"}])
    assert files == {get_file_name("").split("/")[-1]: ("one of the course's cells", 1),
                     get_file_name("y = 2\n").split("/")[-1]: ("one of the course's cells", 2)}


def test_the_first_and_last_lines_of_a_cell_are_lines_of_it():
    """Are line 1 and the cell's last line accepted as lines of it, and the type read before the first colon only?"""
    files = _files()
    name = next(k for k, v in files.items() if v[0].startswith("your answer"))
    where = " of your answer cell pick_solution"
    assert confine.error("IndexError: a: b", [name, 1], files) == "IndexError at line 1" + where
    assert confine.error("KeyError", [name, 4], files) == "KeyError at line 4" + where


def test_a_nested_failed_record_keeps_its_line():
    """Does a failed record nested in a trace keep the line of the student's cell it names, and a successful record
    that happens to hold an 'error' key stay a success?"""
    files = _files()
    name = next(k for k, v in files.items() if v[0].startswith("your answer"))
    words = frozenset({"traces", "call", "ok", "value"})
    record = {"traces": [{"call": {"ok": False, "error": "ZeroDivisionError: x", "where": [name, 2]}}],
              "value": {"ok": True, "value": 1, "error": "x"}}
    assert confine.evidence(record, words, files) == {
        "traces": [{"call": {"ok": False, "error": "ZeroDivisionError at line 2 of your answer cell pick_solution"}}],
        "value": {"ok": True, "value": 1, "(key 2)": confine.TEXT}}


def test_a_message_of_exactly_the_cap_is_kept_whole():
    """Is a message of exactly 1000 characters left as it is (only a longer one is cut)?"""
    assert confine.message("y" * confine.MAX_CHARS) == "y" * confine.MAX_CHARS
