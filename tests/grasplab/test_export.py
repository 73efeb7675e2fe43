"""python -m grasplab export: the solution cells as importable modules."""

from __future__ import annotations

import importlib
import io
import json
import subprocess
import sys
import warnings
from pathlib import Path

import nbformat
import pytest

from autograder.core import registry
from autograder.engine import inkernel
from grasplab.export import (
    MODULES,
    Cell,
    ExportError,
    defined_and_used,
    export,
    group_cells,
    import_block,
    module_sources,
    notebook_imports,
    read_cells,
)
from helpers import REPO

LAB = registry.get("lab07_01")
NARROW = next(m for m in LAB.mutants if m.name == "narrow_width")

TAGS = {"pose_solution": "grasp_planner", "side_solution": "grasp_planner", "control_solution": "gripper_controller",
        "pick_solution": "gripper_controller", "metrics_solution": "grasp_evaluation",
        "slip_solution": "gripper_controller"}
CHECKS = {
    "grasp_planner.generate_top_grasp": ("pose_position", "pose_orientation", "pose_width"),
    "gripper_controller.GripperController": ("control_reach", "control_width", "control_force"),
    "gripper_controller.execute_pick": ("pick_lift", "pick_hold", "pick_contacts", "pick_table"),
    "grasp_evaluation.evaluate_grasp_quality": ("metrics_contacts", "metrics_force", "metrics_span", "metrics_score"),
}


def _write(nb: nbformat.NotebookNode, path: Path) -> Path:
    nbformat.write(nb, path)
    return path


def _import_exported(out: Path) -> dict[str, object]:
    """The exported modules, imported from ``out`` (and forgotten again, so tests do not share them)."""
    sys.path.insert(0, str(out))
    try:
        for name in MODULES:
            sys.modules.pop(name, None)
        return {name: importlib.import_module(name) for name in MODULES}
    finally:
        sys.path.remove(str(out))
        for name in MODULES:
            sys.modules.pop(name, None)


def _cell(nb, grade_id):
    return next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id)


def _failed_checks(modules: dict[str, object]) -> list[str]:
    failed = []
    for target, grade_ids in CHECKS.items():
        module, name = target.split(".")
        for grade_id in grade_ids:
            try:
                inkernel.check(LAB.id, grade_id, getattr(modules[module], name))
            except AssertionError:
                failed.append(grade_id)
    return failed


def test_source_and_release_tag_each_solution_cell_with_its_module():
    """Does every solution cell carry its documented module tag, in the source and in nbgrader's release alike?"""
    for path in (LAB.source, LAB.release):
        nb = nbformat.read(path, as_version=4)
        solutions = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution")]
        tags = {c.metadata["nbgrader"]["grade_id"]: c.metadata.get("tags") for c in solutions}
        assert tags == {gid: [f"module:{module}"] for gid, module in TAGS.items()}, path


def test_exported_reference_passes_the_hidden_checks_as_modules(tmp_path, monkeypatch):
    """Imported as plain modules, does the exported reference pass every hidden check of the lab?

    The checks run in this process, as the instructor notebook's hidden cells do when debugging the
    course, so they need GRASPLAB_IN_KERNEL_CHECKS=1."""
    monkeypatch.setenv(inkernel.FLAG, "1")
    assert {gid: target.split(".")[1] for target, gids in CHECKS.items() for gid in gids} == \
        {c.grade_id: c.function for c in LAB.cells}, "CHECKS should name every graded cell and its function"
    exported = export(_write(LAB.submission(None), tmp_path / LAB.notebook), tmp_path / "out")
    assert sorted(exported.paths) == sorted(MODULES) and exported.warnings == ()
    assert _failed_checks(_import_exported(tmp_path / "out")) == []


def test_exported_mutant_fails_its_own_check(tmp_path, monkeypatch):
    """Is it the exported code that the checks judge: does a too-narrow opening fail pose_width and nothing else?"""
    monkeypatch.setenv(inkernel.FLAG, "1")  # the hidden checks, in this process (debugging the course)
    export(_write(LAB.submission(NARROW), tmp_path / LAB.notebook), tmp_path / "out")
    assert _failed_checks(_import_exported(tmp_path / "out")) == ["pose_width"]


def test_modules_carry_their_imports_and_import_in_a_fresh_interpreter(tmp_path):
    """Do the modules hold the notebook's imports they need, and import on their own in a new Python?"""
    exported = export(_write(LAB.submission(None), tmp_path / LAB.notebook), tmp_path / "out")
    controller = exported.paths["gripper_controller"].read_text(encoding="utf-8")
    assert "from grasplab.kinematics import arm_targets, quat_angle\nimport mujoco\nimport numpy as np\n" in controller
    assert "import numpy as np" in exported.paths["grasp_planner"].read_text(encoding="utf-8")
    code = "import grasp_planner, gripper_controller, grasp_evaluation; print(gripper_controller.GripperController)"
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path / "out", capture_output=True, text=True,
                         env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "osmesa"}, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "gripper_controller.GripperController" in run.stdout


def test_helper_cells_and_names_from_other_modules_are_taken_along(tmp_path):
    """Does a tagged helper cell join its module, with a name from another module imported from it, and an
    undefined notebook variable named in a warning?"""
    nb = LAB.submission(None)
    helper = nbformat.v4.new_code_cell(
        "def grasp_height(object_pos, object_size):\n"
        "    \"\"\"z of gripper_base at the top grasp, m.\"\"\"\n"
        "    return generate_top_grasp(object_pos, object_size)[1][2]\n\n\n"
        "def default_box():\n    return object_body_id\n")
    helper.metadata["tags"] = ["module:grasp_evaluation"]
    nb.cells.append(helper)
    exported = export(_write(nb, tmp_path / LAB.notebook), tmp_path / "out")
    text = exported.paths["grasp_evaluation"].read_text(encoding="utf-8")
    assert "from grasp_planner import generate_top_grasp" in text and text.rstrip().endswith("return object_body_id")
    assert len(exported.warnings) == 1 and "'object_body_id'" in exported.warnings[0]
    modules = _import_exported(tmp_path / "out")
    assert modules["grasp_evaluation"].grasp_height([0, 0, 0.4], [0.02, 0.02, 0.03]) == pytest.approx(0.45)


def test_missing_tag_is_a_clear_error_and_nothing_is_written(tmp_path):
    """Without its module tag, is the metrics cell named in the error, with the tag to add, and no file written?"""
    nb = LAB.submission(None)
    _cell(nb, "metrics_solution").metadata.pop("tags")
    with pytest.raises(ExportError) as caught:
        export(_write(nb, tmp_path / LAB.notebook), tmp_path / "out")
    message = str(caught.value)
    assert "metrics_solution: a solution cell without a module tag" in message and "module:<name>" in message
    assert not (tmp_path / "out").exists()


def test_unfilled_stub_names_the_function_to_write(tmp_path):
    """On the untouched release, does the error name each function that still raises NotImplementedError?"""
    with pytest.raises(ExportError) as caught:
        export(LAB.release, tmp_path / "out")
    message = str(caught.value)
    assert "pose_solution: generate_top_grasp (line" in message
    assert "control_solution: GripperController.move_to_pose (line" in message
    assert message.count("still has the stub") == 12


def test_unknown_tag_and_magics_are_clear_errors(tmp_path):
    """Is a misspelt module tag refused with the valid names, and a %magic in a tagged cell refused by name?"""
    nb = LAB.submission(None)
    _cell(nb, "side_solution").metadata["tags"] = ["module:grasp_planer"]
    with pytest.raises(ExportError, match="unknown module in tag module:grasp_planer; use one of grasp_planner"):
        export(_write(nb, tmp_path / "a.ipynb"), tmp_path / "out")
    nb = LAB.submission(None)
    _cell(nb, "side_solution").source += "\n%timeit generate_side_grasp([0, 0, 0], [0.02, 0.02, 0.02])\n"
    with pytest.raises(ExportError, match=r"side_solution \(grasp_planner\): invalid syntax at line 35: '%timeit"):
        export(_write(nb, tmp_path / "b.ipynb"), tmp_path / "out")


def test_command_line_exit_status_and_messages(tmp_path):
    """Does `python -m grasplab export` print the written paths and exit 0, and exit 1 with the error on stderr?"""
    solved = _write(LAB.submission(None), tmp_path / LAB.notebook)
    ok = subprocess.run([sys.executable, "-m", "grasplab", "export", str(solved), "--out", str(tmp_path / "out")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.split() == [str(tmp_path / "out" / f"{m}.py") for m in MODULES]
    broken = tmp_path / "broken.ipynb"
    broken.write_text("{not json", encoding="utf-8")
    bad = subprocess.run([sys.executable, "-m", "grasplab", "export", str(broken), "--out", str(tmp_path / "o2")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1 and bad.stderr.startswith("error: ") and "not a readable Jupyter notebook" in bad.stderr


def test_student_commands_import_neither_nbgrader_nor_the_autograder():
    """Do the student library's export, validate and plots modules load without nbgrader or autograder?"""
    code = ("import sys, grasplab.export, grasplab.validate, grasplab.plots, grasplab.__main__; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('nbgrader', 'autograder', 'nbformat')))")
    run = subprocess.run([sys.executable, "-c", code], cwd="/", capture_output=True, text=True, timeout=120,
                         env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "osmesa"})
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout.replace("'", '"')) == []
    for name in ("export.py", "validate.py", "plots.py", "__main__.py"):
        text = (REPO / "source" / "grasplab" / name).read_text(encoding="utf-8")
        assert "import nbgrader" not in text and "autograder" not in text, name


# -- each step on its own, with small notebooks written here ----------------------------------------------------

PLANNER, CONTROLLER, EVALUATION = (f"module:{m}" for m in MODULES)
ONE_OF = "grasp_planner, gripper_controller, grasp_evaluation"


def _header(module: str, notebook: str = "lab.ipynb") -> str:
    return (f'"""{module}: exported from {notebook} by `python -m grasplab export`.\n\n'
            'Edit the notebook, not this file.\n"""\n')


def _code(source: str, label: str = "cell 0", tags: tuple[str, ...] = (), solution: bool = False) -> Cell:
    return Cell(index=0, label=label, source=source, tags=tags, solution=solution)


def _problems(error: pytest.ExceptionInfo) -> list[str]:
    """The problems an ExportError lists, after its first line."""
    first, *rest = str(error.value).split("\n  ")
    assert first == "cannot export:"
    return rest


def test_read_cells_takes_the_code_cells_with_their_label_text_tags_and_flag(tmp_path):
    """Are only the code cells read, each with its index among all cells, its grade id or ``cell <index>`` as label,
    its text (joined from a list, empty when missing, a number as text), its tags as strings and its solution flag,
    also when the metadata is null?"""
    path = tmp_path / "nb.ipynb"
    path.write_text(json.dumps({"cells": [
        {"cell_type": "markdown", "source": "# title", "metadata": {}},
        {"cell_type": "code", "source": ["def f():\n", "    return 1\n"],
         "metadata": {"nbgrader": {"grade_id": "f_solution", "solution": True}, "tags": [PLANNER, 7]}},
        {"cell_type": "code", "metadata": None},
        {"cell_type": "code", "source": "x = 1", "metadata": {"nbgrader": None, "tags": None}},
        {"cell_type": "code", "source": "y", "metadata": {"nbgrader": {"grade_id": "", "solution": 0}}},
        {"cell_type": "code", "source": 7, "metadata": {}},
    ]}), encoding="utf-8")
    assert read_cells(path) == [Cell(1, "f_solution", "def f():\n    return 1\n", (PLANNER, "7"), True),
                                Cell(2, "cell 2", "", (), False), Cell(3, "cell 3", "x = 1", (), False),
                                Cell(4, "cell 4", "y", (), False), Cell(5, "cell 5", "7", (), False)]


@pytest.mark.parametrize(("content", "reason"), [
    (None, "FileNotFoundError: [Errno 2] No such file or directory: '{path}'"),
    (b"{not json", "JSONDecodeError: Expecting property name enclosed in double quotes: line 1 column 2 (char 1)"),
    (b"{}", "KeyError: 'cells'"),
    (b"[]", "TypeError: list indices must be integers or slices, not str"),
    (b"\xff", "UnicodeDecodeError: 'utf-8' codec can't decode byte 0xff in position 0: invalid start byte"),
], ids=["missing", "not-json", "no-cells", "a-list", "not-utf8"])
def test_what_is_not_a_notebook_is_refused_with_the_reason(tmp_path, content, reason):
    """Is a missing, non-JSON, cell-less, non-object or non-UTF-8 file refused with its name and the reason?"""
    path = tmp_path / "nb.ipynb"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ExportError) as caught:
        read_cells(path)
    assert str(caught.value) == f"{path} is not a readable Jupyter notebook ({reason.format(path=path)})"


def test_a_cells_modules_are_its_module_tags():
    """Are a cell's modules the names after ``module:`` of its tags, stripped, in order, other tags left out?"""
    cell = _code("", tags=("skip", "module: grasp_planner ", "Module:x", " module:y", "module:gripper_controller"))
    assert cell.modules == ("grasp_planner", "gripper_controller")


def test_stubs_are_named_by_the_function_and_class_around_them():
    """Is every ``raise NotImplementedError()`` left in a tagged cell named by its enclosing functions and classes
    (or the cell's top level) and its line, word for word, and is an untagged cell's stub, a raise with a message or
    a cell that does not parse no problem?"""
    stubs = _code("def outer():\n    raise NotImplementedError()\n\n\nclass A:\n    def m(self):\n        if True:\n"
                  "            raise NotImplementedError()\n\n    async def n(self):\n"
                  "        raise NotImplementedError()\n\n\n"
                  "raise NotImplementedError()\nraise NotImplementedError('not the stub')\n", "lab", (PLANNER,))
    fine = [_code("raise NotImplementedError()\n", "cell 1"), _code("def f(:\n", "cell 2", (CONTROLLER,)),
            _code("x = 1\n", "cell 3", (EVALUATION,))]
    with pytest.raises(ExportError) as caught:
        group_cells([stubs, *fine])
    stub = "still has the stub `raise NotImplementedError()`; replace it with your code"
    assert _problems(caught) == [f"lab: the cell's top level (line 14) {stub}", f"lab: outer (line 2) {stub}",
                                 f"lab: A.n (line 11) {stub}", f"lab: A.m (line 8) {stub}"]


def test_every_tagging_problem_is_listed_word_for_word():
    """Are an untagged solution cell, an unknown module and a cell with two module tags each listed, word for word and
    in order, with no 'no cell is tagged' problem while a solution cell lacks its tag; and without one, is each
    module that no cell is tagged for listed?"""
    cells = [_code("x = 1\n", "a_solution", solution=True), _code("y = 1\n", "b", ("module:grasp_planer",)),
             _code("z = 1\n", "c", (PLANNER, EVALUATION), solution=True), _code("w = 1\n", "cell 3")]
    with pytest.raises(ExportError) as caught:
        group_cells(cells)
    assert _problems(caught) == [
        f"a_solution: a solution cell without a module tag; add the cell tag module:<name> with <name> one of {ONE_OF}",
        f"b: unknown module in tag module:grasp_planer; use one of {ONE_OF}",
        "c: tagged for 2 modules (grasp_planner, grasp_evaluation); keep one tag"]
    with pytest.raises(ExportError) as caught:
        group_cells([cells[3], _code("v = 1\n", "d", (PLANNER,), solution=True)])
    assert _problems(caught) == [
        "no cell is tagged module:gripper_controller; tag the solution cells that belong to it",
        "no cell is tagged module:grasp_evaluation; tag the solution cells that belong to it"]


def test_cells_are_grouped_by_module_in_notebook_order():
    """Does each module get its tagged cells in notebook order, and cells without a tag none?"""
    first, second = _code("a = 1\n", "p1", (PLANNER,), True), _code("b = 1\n", "p2", (" x", PLANNER))
    control, evaluation = _code("c = 1\n", "c", (CONTROLLER,), True), _code("d = 1\n", "e", (EVALUATION,))
    groups = group_cells([first, _code("raise NotImplementedError()\n"), control, second, evaluation])
    assert groups == {"grasp_planner": [first, second], "gripper_controller": [control],
                      "grasp_evaluation": [evaluation]}
    assert list(groups) == list(MODULES)


def test_the_notebooks_imports_bind_their_first_names():
    """Is each name a top-level import binds mapped to its own import statement (the first one wins, relative and
    dotted imports as written, ``__future__`` and nested imports left out), also after a cell that does not
    parse?"""
    cells = [_code("%matplotlib inline\nimport sys\n"),
             _code("from __future__ import annotations\nimport os.path\nimport numpy as np, json\n"
                   "from .sibling import helper as h, other\nfrom . import pkg\nif True:\n    import inside\n"),
             _code("import numpy.linalg as np\nfrom collections import OrderedDict\n")]
    assert notebook_imports(cells) == {
        "os": "import os.path", "np": "import numpy as np", "json": "import json",
        "h": "from .sibling import helper as h", "other": "from .sibling import other", "pkg": "from . import pkg",
        "OrderedDict": "from collections import OrderedDict"}


def test_defined_and_used_names_are_exact():
    """Are a module's defined names the ones it binds at top level (imports too), and its used names the globals it
    reads at top level or in any nested function or class, builtins left out?"""
    source = ("import os\nfrom m import n\nx = 1\nprint(y)\n\n\ndef f(a):\n    b = a\n    return b + z + len(x)\n\n\n"
              "class C:\n    def m(self):\n        def inner():\n            return deep\n        return inner\n")
    assert defined_and_used(source) == ({"os", "n", "x", "f", "C"}, {"y", "z", "x", "deep"})


def test_a_warning_python_gives_while_reading_the_names_is_located_in_module():
    """Is a warning Python gives while defined_and_used reads a module's names (an invalid escape sequence: a
    DeprecationWarning before Python 3.12, a SyntaxWarning from it) located at its line of ``<module>``?"""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert defined_and_used('x = 1\npattern = "\\d+"\n') == ({"x", "pattern"}, set())
    category = SyntaxWarning if sys.version_info >= (3, 12) else DeprecationWarning
    assert [(w.category, str(w.message), w.filename, w.lineno) for w in caught] == [
        (category, "invalid escape sequence '\\d'", "<module>", 2)]


def test_import_lines_are_merged_per_module_and_ordered_grasplab_first():
    """Are the import lines merged into one ``from`` line per module (names sorted, relative ones as written) and
    ordered: grasplab first, then plain imports before ``from`` lines, each group alphabetically?"""
    statements = {"import zlib", "import numpy as np", "from abc import ABC", "from abc import abstractmethod",
                  "from grasplab.kinematics import quat_angle", "import grasplab", "from .sibling import helper",
                  "from . import pkg", "from grasplab import load_scene", "from m import a as b"}
    assert import_block(statements).split("\n") == [
        "import grasplab", "from grasplab import load_scene", "from grasplab.kinematics import quat_angle",
        "import numpy as np", "import zlib", "from . import pkg", "from .sibling import helper",
        "from abc import ABC, abstractmethod", "from m import a as b"]
    assert import_block(set()) == ""


def test_module_sources_are_header_imports_and_cells_word_for_word():
    """Is each module its header naming the notebook, the imports it needs (from the notebook, or from the module
    that defines a name), then its cells three lines apart; with no import block when it needs none, and one
    warning per name nothing defines, in name order?"""
    planner = [_code("\n\ndef plan(size):\n    return np.zeros(size) + OFFSET\n\n", "p", (PLANNER,)),
               _code("OFFSET = 1.0\n", "o", (PLANNER,))]
    groups = {"grasp_planner": planner, "gripper_controller": [_code("def act():\n    return plan(3), scene, other\n")],
              "grasp_evaluation": [_code("def score():\n    return 1\n")]}
    sources, warnings = module_sources(groups, {"np": "import numpy as np", "os": "import os"}, "lab.ipynb")
    assert sources == {
        "grasp_planner": _header("grasp_planner") + "\nimport numpy as np\n\n\n"
        "def plan(size):\n    return np.zeros(size) + OFFSET\n\n\nOFFSET = 1.0\n",
        "gripper_controller": _header("gripper_controller") + "\nfrom grasp_planner import plan\n\n\n"
        "def act():\n    return plan(3), scene, other\n",
        "grasp_evaluation": _header("grasp_evaluation") + "\n\ndef score():\n    return 1\n"}
    assert warnings == [f"gripper_controller.py uses {name!r}, which no import or exported cell defines (a notebook "
                        "variable?); that code fails when it runs" for name in ("other", "scene")]


def test_cells_that_do_not_compile_are_each_named_with_their_line():
    """Is every tagged cell that does not compile named with its module, the error, its line and its code (none when
    Python gives none), word for word, however many modules they are in?"""
    groups = {"grasp_planner": [_code("x = 1\n%timeit f()\n", "a")], "gripper_controller": [_code("!ls\n", "b")],
              "grasp_evaluation": [_code("y = 1\n"), _code("return y\n", "c")]}
    with pytest.raises(ExportError) as caught:
        module_sources(groups, {}, "lab.ipynb")
    magic = "IPython syntax such as %magic or !command cannot be exported, move it to another cell"
    assert _problems(caught) == [f"a (grasp_planner): invalid syntax at line 2: '%timeit f()'; {magic}",
                                 f"b (gripper_controller): invalid syntax at line 1: '!ls'; {magic}",
                                 f"c (grasp_evaluation): 'return' outside function at line 1: ''; {magic}"]


def test_cells_that_compile_alone_but_not_as_one_module_are_refused():
    """Are cells that each compile but not together (a ``global`` below a cell that assigns the name, a ``__future__``
    import that lands below the import lines) refused with the module and the line, instead of failing later; and
    only once every cell compiles on its own?"""
    groups = {"grasp_planner": [_code("x = 1\n"), _code("global x\nx = 2\n")],
              "gripper_controller": [_code("from __future__ import annotations\n\nA = np.pi\n")],
              "grasp_evaluation": [_code("from __future__ import annotations\n\nB = np.e\n")]}
    with pytest.raises(ExportError) as caught:
        module_sources(groups, {"np": "import numpy as np"}, "lab.ipynb")
    assert _problems(caught) == [
        "grasp_planner: its cells compile one by one but not as one module: name 'x' is assigned to before global "
        "declaration: 'global x'"]
    groups["grasp_planner"] = [_code("x = 1\n")]
    with pytest.raises(ExportError) as caught:
        module_sources(groups, {"np": "import numpy as np"}, "lab.ipynb")
    assert _problems(caught) == [
        f"{module}: its cells compile one by one but not as one module: from __future__ imports must occur at the "
        "beginning of the file: 'from __future__ import annotations'" for module in ("gripper_controller",
                                                                                      "grasp_evaluation")]
    groups["grasp_evaluation"] = [_code("%ls\n", "e")]  # a cell that does not compile: the modules wait for it
    with pytest.raises(ExportError) as caught:
        module_sources(groups, {"np": "import numpy as np"}, "lab.ipynb")
    assert _problems(caught) == ["e (grasp_evaluation): invalid syntax at line 1: '%ls'; IPython syntax such as "
                                 "%magic or !command cannot be exported, move it to another cell"]


def test_export_writes_one_file_per_module_named_after_the_notebook(tmp_path):
    """Does export write the three modules into a new nested folder (and again into it), each file headed by the
    notebook's name, and return their paths and the warnings?"""
    cells = [{"cell_type": "code", "source": source, "metadata": {"tags": [tag]}}
             for source, tag in (("import math\n", PLANNER), ("def r():\n    return math.pi\n", PLANNER),
                                 ("def c():\n    return r() + k\n", CONTROLLER), ("E = 1\n", EVALUATION))]
    notebook = tmp_path / "my lab.ipynb"
    notebook.write_text(json.dumps({"cells": cells}), encoding="utf-8")
    out = tmp_path / "a" / "b"
    for _ in range(2):
        exported = export(notebook, out)
        assert exported.paths == {m: out / f"{m}.py" for m in MODULES}
        assert exported.warnings == ("gripper_controller.py uses 'k', which no import or exported cell defines (a "
                                     "notebook variable?); that code fails when it runs",)
    texts = {m: p.read_text(encoding="utf-8") for m, p in exported.paths.items()}
    assert texts == {"grasp_planner": _header("grasp_planner", "my lab.ipynb") + "\n\nimport math\n\n\n"
                     "def r():\n    return math.pi\n",
                     "gripper_controller": _header("gripper_controller", "my lab.ipynb") +
                     "\nfrom grasp_planner import r\n\n\ndef c():\n    return r() + k\n",
                     "grasp_evaluation": _header("grasp_evaluation", "my lab.ipynb") + "\n\nE = 1\n"}


def test_a_non_ascii_notebook_is_read_and_written_as_utf8_where_the_locale_is_not(tmp_path, monkeypatch):
    """Where the locale's encoding is ASCII, is a notebook with non-ASCII code (a comment and a string) still read as
    UTF-8 and its module written as UTF-8, byte for byte?"""
    cells = [{"cell_type": "code", "source": source, "metadata": {"tags": [tag]}}
             for source, tag in (("# width \u2264 8.5 cm\nW = 0.085\n", PLANNER), ("UNIT = '\u00b5m'\n", CONTROLLER),
                                 ("E = 1\n", EVALUATION))]
    notebook = tmp_path / "lab.ipynb"
    notebook.write_bytes(json.dumps({"cells": cells}, ensure_ascii=False).encode("utf-8"))

    def locale_is_ascii(encoding, stacklevel=2):
        return "ascii" if encoding is None else encoding

    monkeypatch.setattr(io, "text_encoding", locale_is_ascii)
    exported = export(notebook, tmp_path / "out")
    assert {m: p.read_bytes() for m, p in exported.paths.items()} == {
        "grasp_planner": (_header("grasp_planner") + "\n\n# width \u2264 8.5 cm\nW = 0.085\n").encode("utf-8"),
        "gripper_controller": (_header("gripper_controller") + "\n\nUNIT = '\u00b5m'\n").encode("utf-8"),
        "grasp_evaluation": (_header("grasp_evaluation") + "\n\nE = 1\n").encode("utf-8")}
