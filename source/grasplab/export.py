"""Your solution cells as Python modules: ``python -m grasplab export NOTEBOOK --out DIR``.

Each code cell that belongs to a module carries the cell tag ``module:<name>`` (in JupyterLab:
the gear icon on the right, "Cell tags"). The lab's cells are tagged already:

| cell | module |
|---|---|
| ``pose_solution``, ``side_solution`` | ``grasp_planner`` |
| ``control_solution``, ``pick_solution`` | ``gripper_controller`` |
| ``metrics_solution`` | ``grasp_evaluation`` |

Tag a cell of your own helpers with one of these to take it along. A module is the tagged
cells in notebook order, below the imports it needs: the notebook's own import statements for
every name the cells use, and ``from <module> import <name>`` for a name another exported
module defines. Every solution cell must carry a tag and hold no ``raise NotImplementedError()``
stub, or nothing is written and the error says which cell to fix.

The notebook is read as plain JSON: exporting needs neither Jupyter nor nbgrader.
"""

from __future__ import annotations

import ast
import builtins
import json
import symtable
from dataclasses import dataclass
from pathlib import Path

MODULES = ("grasp_planner", "gripper_controller", "grasp_evaluation")
TAG_PREFIX = "module:"
STUB = "raise NotImplementedError()"
HEADER = '"""{module}: exported from {notebook} by `python -m grasplab export`.\n\n' \
    'Edit the notebook, not this file.\n"""\n'


class ExportError(ValueError):
    """The notebook cannot be exported as it is; the message lists every cell to fix."""


@dataclass(frozen=True)
class Cell:
    """One code cell of the notebook.

    Attributes:
        index: position among all cells, from 0.
        label: the nbgrader ``grade_id``, or ``cell <index>`` when there is none.
        source: the code.
        tags: the cell tags.
        solution: whether nbgrader marks it as a solution cell.
    """

    index: int
    label: str
    source: str
    tags: tuple[str, ...]
    solution: bool

    @property
    def modules(self) -> tuple[str, ...]:
        """The module names of the cell's ``module:`` tags."""
        return tuple(t[len(TAG_PREFIX):].strip() for t in self.tags if t.startswith(TAG_PREFIX))


@dataclass(frozen=True)
class Exported:
    """What :func:`export` wrote.

    Attributes:
        paths: module name -> path of the written ``.py`` file.
        warnings: names the modules use that nothing exported defines (they will fail when used).
    """

    paths: dict[str, Path]
    warnings: tuple[str, ...]


def read_cells(notebook: Path) -> list[Cell]:
    """The code cells of the ``.ipynb`` file ``notebook``; ExportError if it is not one."""
    try:
        nb = json.loads(Path(notebook).read_text(encoding="utf-8"))
        raw_cells = nb["cells"]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ExportError(f"{notebook} is not a readable Jupyter notebook ({type(exc).__name__}: {exc})") from exc
    cells = []
    for index, raw in enumerate(raw_cells):
        if raw.get("cell_type") != "code":
            continue
        meta = raw.get("metadata") or {}
        grading = meta.get("nbgrader") or {}
        source = raw.get("source", "")
        cells.append(Cell(index=index, label=str(grading.get("grade_id") or f"cell {index}"),
                          source="".join(source) if isinstance(source, list) else str(source),
                          tags=tuple(str(t) for t in meta.get("tags") or ()), solution=bool(grading.get("solution"))))
    return cells


def _stub_problems(cell: Cell) -> list[str]:
    """One message per ``raise NotImplementedError()`` stub left in ``cell``, naming its function."""
    problems = []
    try:
        tree = ast.parse(cell.source)
    except SyntaxError:
        return []  # reported as a syntax error of the module instead
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and ast.unparse(node) == STUB:
            names, up = [], parents.get(node)
            while up is not None:
                if isinstance(up, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    names.append(up.name)
                up = parents.get(up)
            where = ".".join(reversed(names)) or "the cell's top level"
            problems.append(f"{cell.label}: {where} (line {node.lineno}) still has the stub `{STUB}`; "
                            "replace it with your code")
    return problems


def group_cells(cells: list[Cell]) -> dict[str, list[Cell]]:
    """module name -> its cells in notebook order; ExportError listing every untagged or unfilled cell."""
    problems: list[str] = []
    groups: dict[str, list[Cell]] = {m: [] for m in MODULES}
    for cell in cells:
        modules = cell.modules
        if cell.solution and not modules:
            problems.append(f"{cell.label}: a solution cell without a module tag; add the cell tag "
                            f"module:<name> with <name> one of {', '.join(MODULES)}")
        for module in modules:
            if module not in groups:
                problems.append(f"{cell.label}: unknown module in tag {TAG_PREFIX}{module}; use one of "
                                f"{', '.join(MODULES)}")
            else:
                groups[module].append(cell)
        if len(modules) > 1:
            problems.append(f"{cell.label}: tagged for {len(modules)} modules ({', '.join(modules)}); keep one tag")
        if modules:
            problems.extend(_stub_problems(cell))
    untagged = any(c.solution and not c.modules for c in cells)
    for module, members in groups.items():
        if not members and not untagged:
            problems.append(f"no cell is tagged {TAG_PREFIX}{module}; tag the solution cells that belong to it")
    if problems:
        raise _refusal(problems)
    return groups


def notebook_imports(cells: list[Cell]) -> dict[str, str]:
    """Bound name -> the import statement that binds it, from the top level of every code cell."""
    found: dict[str, str] = {}
    for cell in cells:
        try:
            tree = ast.parse(cell.source)
        except SyntaxError:
            continue  # a cell with IPython magics, or broken code: its imports are not used
        for node in tree.body:
            if isinstance(node, ast.Import):
                for alias in node.names:
                    name = alias.asname or alias.name.split(".")[0]
                    found.setdefault(name, ast.unparse(ast.Import(names=[alias])))
            elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
                for alias in node.names:
                    statement = ast.ImportFrom(module=node.module, names=[alias], level=node.level)
                    found.setdefault(alias.asname or alias.name, ast.unparse(statement))
    return found


def defined_and_used(source: str) -> tuple[set[str], set[str]]:
    """(top-level names the code binds, global names it reads anywhere) of module ``source``."""
    table = symtable.symtable(source, "<module>", "exec")
    defined = {s.get_name() for s in table.get_symbols() if s.is_assigned() or s.is_imported()}
    used = {s.get_name() for s in table.get_symbols() if s.is_referenced()}
    stack = list(table.get_children())
    while stack:
        child = stack.pop()
        used |= {s.get_name() for s in child.get_symbols() if s.is_referenced() and s.is_global()}
        stack.extend(child.get_children())
    return defined, used - set(dir(builtins))


def import_block(statements: set[str]) -> str:
    """The import lines of ``statements``, one ``from`` line per module; grasplab first, as it must
    select the renderer before mujoco loads."""
    plain, from_names = set(), {}
    for statement in statements:
        node = ast.parse(statement).body[0]
        if isinstance(node, ast.ImportFrom):
            source = "." * node.level + (node.module or "")
            from_names.setdefault(source, set()).add(ast.unparse(node).split(" import ")[1])
        else:
            plain.add(statement)
    lines = [*plain, *(f"from {module} import {', '.join(sorted(names))}" for module, names in from_names.items())]

    def key(line: str) -> tuple[bool, bool, str]:
        return line.split()[1].split(".")[0] != "grasplab", line.startswith("from "), line

    return "\n".join(sorted(lines, key=key))


def module_sources(groups: dict[str, list[Cell]], imports: dict[str, str], notebook_name: str
                   ) -> tuple[dict[str, str], list[str]]:
    """(module name -> its source text, warnings); ExportError when a module's code does not compile."""
    bodies = {m: "\n\n\n".join(c.source.strip() for c in cells) + "\n" for m, cells in groups.items()}
    problems: list[str] = []
    names: dict[str, tuple[set[str], set[str]]] = {}
    for module, body in bodies.items():
        for cell in groups[module]:
            try:
                compile(cell.source, cell.label, "exec")
            except SyntaxError as exc:
                code = (exc.text or "").strip()
                problems.append(f"{cell.label} ({module}): {exc.msg} at line {exc.lineno}: {code!r}; IPython syntax "
                                "such as %magic or !command cannot be exported, move it to another cell")
        if not problems:
            try:
                names[module] = defined_and_used(body)
            except SyntaxError as exc:  # every cell compiles alone, not all of them together (say, a `global`)
                problems.append(_not_one_module(module, body, exc))
    if problems:
        raise _refusal(problems)
    owners = {name: m for m, (defined, _) in names.items() for name in defined}
    sources, warnings = {}, []
    for module, (defined, used) in names.items():
        needed = set()
        for name in sorted(used - defined):
            if name in imports:
                needed.add(imports[name])
            elif name in owners:
                needed.add(f"from {owners[name]} import {name}")
            else:
                warnings.append(f"{module}.py uses {name!r}, which no import or exported cell defines "
                                "(a notebook variable?); that code fails when it runs")
        header = HEADER.format(module=module, notebook=notebook_name)
        imports_text = import_block(needed)
        sources[module] = header + (f"\n{imports_text}\n" if imports_text else "") + "\n\n" + bodies[module]
        try:  # a `from __future__` import is only allowed at the top of the module, above the import lines
            compile(sources[module], f"{module}.py", "exec")
        except SyntaxError as exc:
            problems.append(_not_one_module(module, sources[module], exc))
    if problems:
        raise _refusal(problems)
    return sources, warnings


def _refusal(problems: list[str]) -> ExportError:
    """The one error that lists every problem found, one per line."""
    return ExportError("cannot export:\n  " + "\n  ".join(problems))


def _not_one_module(module: str, text: str, exc: SyntaxError) -> str:
    """The problem of a module whose cells compile one by one but not as the module ``text``."""
    line = text.splitlines()[exc.lineno - 1].strip()  # exc.text is None for these errors
    return f"{module}: its cells compile one by one but not as one module: {exc.msg}: {line!r}"


def export(notebook: Path, out: Path) -> Exported:
    """Write ``grasp_planner.py``, ``gripper_controller.py`` and ``grasp_evaluation.py`` into ``out``.

    Raises:
        ExportError: the notebook is unreadable, a solution cell lacks its tag or still has a
            stub, or a module's code does not compile. Nothing is written then.
    """
    cells = read_cells(notebook)
    sources, warnings = module_sources(group_cells(cells), notebook_imports(cells), Path(notebook).name)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for module, text in sources.items():
        paths[module] = out / f"{module}.py"
        paths[module].write_text(text, encoding="utf-8")
    return Exported(paths, tuple(warnings))
