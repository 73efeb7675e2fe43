"""Mutation score of the modules that decide a grade, measured with mutmut 3, in two lanes.

    python benchmarks/mutation.py --out out/mutation.json [--module judges,intake] [--lane fast,whole]
                                  [--jobs 2] [--survivors out/mutation-survivors.txt] [--write-docs]
    python benchmarks/mutation.py --from-json out/mutation.json --write-docs   (tables only, no run)

Modules (the JSON keys under ``modules``; ``--module`` picks some):
- ``judges``, ``judges_extensions``, ``oracles``: the verdicts of both assignments and the
  extensions' oracles (closure, perception, reactive, synthesis) that the judges score with;
- ``assemble``, ``intake``, ``quality``: building the graded notebook, reading a submission, and
  the suggested Code Quality;
- ``export``: ``grasplab.export`` (which solution cell goes to which module for the next lab);
  ``lms``: the grade file an instructor uploads;
- ``replay``, ``picks``: the trusted replay of a pick's commands and its lift/hold checks;
- ``cells``: reading nbgrader's cell metadata (grade ids, solution and grade flags, points).

Lanes:
- ``fast``: the fast tests (``-m "not slow"``) of the files in ``FAST_FILES``, a subset of
  ``make test-fast``, so its kill rate is a lower bound of the fast lane's. mutmut runs, for each
  mutant, only the tests that called the mutated function in the test process itself (its
  trampoline records the calls in one stats run), quickest first, until the first failure;
- ``whole``: every fast-lane survivor again, against every test (slow ones included, browser tests
  aside) of the test files listed for its module in ``MODULES``, in a fresh pytest process with
  the mutant switched on. A test that reaches the code only through a subprocess (a kernel, a
  grading worker, ``python -m autograder``) counts here, not in the fast lane.

Both lanes run in a staged copy of the tracked files (``--work``, default a temporary directory):
``grasplab`` is copied beside ``autograder`` so that mutmut, which imports mutated code from its
``mutants/`` folder, mutates both packages under their real module names. Tests that already fail
in the staged copy without any mutant are deselected and listed in the JSON (``deselected``).

The kill rate is killed / (mutants - equivalent); a mutant that no test of a lane ran counts as
surviving, and so does a timeout (a hang is no evidence that a test noticed the mutant). Mutants
judged equivalent are listed in ``EQUIVALENT_FILE`` by a key that survives line shifts (module,
function and a hash of the diff), each with its reason.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
EQUIVALENT_FILE = REPO / "benchmarks" / "mutation_equivalent.txt"
DOCS = REPO / "docs" / "mutation.md"
BEGIN = "<!-- mutation tables: begin (python benchmarks/mutation.py --write-docs) -->"
END = "<!-- mutation tables: end -->"
LANES = ("fast", "whole")
# The fast lane's tests: the files of ``make test-fast`` that call the grading code in the test process. They are
# a subset of the fast lane (the files left out render, start kernels or run nbgrader and cost seconds per
# mutant), so the kill rate measured with them is a lower bound of ``make test-fast``'s.


def test_file(name: str) -> str:
    """The repository path of the test file called ``name`` (``test_judge.py``): the tests mirror the code in
    subfolders of ``tests/``, and each file's name is unique among them."""
    found = sorted(str(p.relative_to(REPO)) for p in (REPO / "tests").rglob(name))
    if len(found) != 1:
        raise LookupError(f"{len(found)} test files are called {name} under tests/ ({found}); name one that exists")
    return found[0]


FAST_FILES = [test_file(f"{name}.py") for name in (
    "test_judge", "test_boundaries", "test_reapply", "test_oracles", "test_ext_judge", "test_closure",
    "test_synthesis", "test_reactive", "test_perception", "test_intake", "test_assemble", "test_quality",
    "test_export", "test_replay", "test_picks", "test_recording", "test_registry", "test_mutants",
    "test_attack_probes", "test_outputs", "test_sweep", "test_secret", "test_lms", "test_confine", "test_budget",
    "test_worker", "test_cells")]
FAST_SELECTION = [*FAST_FILES, "-m", "not slow and not browser", "-p", "no:cacheprovider"]
WHOLE_MARKS = "not browser"
# What the staged copy of the tests needs beside the two packages.
ALSO_COPY = ["notebooks/", "release/", "assets/", "scripts/", "docs/", "js/", "benchmarks/", "nbgrader_config.py",
             "README.md", "environment.txt", "Makefile"]
ASSIGN = "autograder/assignments"
END_TO_END = ["test_batch.py", "test_adversarial.py", "test_honest_variations.py", "test_mutants.py"]


@dataclass(frozen=True)
class Module:
    """Files mutated together, and the test files of its whole lane (in the order they run)."""

    files: tuple[str, ...]
    tests: tuple[str, ...]


MODULES: dict[str, Module] = {
    "judges": Module((f"{ASSIGN}/lab07_01/judges.py",),
                     ("test_judge.py", "test_registry.py", "test_messages.py", "test_sandbox.py", *END_TO_END)),
    "judges_extensions": Module((f"{ASSIGN}/lab07_01_extensions/judges.py",),
                                ("test_ext_judge.py", "test_synthesis.py", "test_closure.py", "test_perception.py",
                                 "test_reactive.py", "test_registry.py", "test_ext_notebook.py", *END_TO_END)),
    "oracles": Module(tuple(f"{ASSIGN}/lab07_01_extensions/oracles/{n}.py"
                            for n in ("closure", "perception", "reactive", "synthesis")),
                      ("test_closure.py", "test_perception.py", "test_reactive.py", "test_synthesis.py",
                       "test_ext_judge.py", "test_sandbox.py", "test_ext_notebook.py", "test_adversarial.py",
                       "test_mutants.py")),
    "assemble": Module(("autograder/engine/assemble.py",),
                       ("test_assemble.py", "test_registry.py", "test_outputs.py", "test_nbgrader_grade.py",
                        *END_TO_END)),
    "intake": Module(("autograder/engine/intake.py",),
                     ("test_intake.py", "test_registry.py", "test_assemble.py", "test_bad_input.py", "test_batch.py")),
    "quality": Module(("autograder/engine/quality.py",),
                      ("test_quality.py", "test_report.py", "test_feedback.py", "test_contract.py", *END_TO_END)),
    "export": Module(("grasplab/export.py",), ("test_export.py", "test_handout.py")),
    "lms": Module(("autograder/engine/lms.py",), ("test_lms.py", "test_assemble.py", "test_feedback.py")),
    "replay": Module(("autograder/core/replay.py",),
                     ("test_replay.py", "test_picks.py", "test_judge.py", "test_recording.py", "test_ext_judge.py",
                      "test_viewer.py", "test_sandbox.py", "test_adversarial.py", "test_mutants.py")),
    "picks": Module(("autograder/core/picks.py",),
                    ("test_picks.py", "test_replay.py", "test_judge.py", "test_recording.py", "test_ext_judge.py",
                     "test_validate.py", "test_sweep.py", "test_inkernel.py", "test_sandbox.py", "test_adversarial.py",
                     "test_mutants.py")),
    "confine": Module(("autograder/engine/confine.py",),
                      ("test_confine.py", "test_worker.py", "test_confine_e2e.py", "test_ext_notebook.py",
                       "test_mutants.py")),
    "cells": Module(("autograder/core/cells.py",),
                    ("test_cells.py", "test_assemble.py", "test_outputs.py", "test_quality.py", "test_registry.py",
                     *END_TO_END)),
    "budget": Module(("autograder/core/budget.py",),
                     ("test_budget.py", "test_worker.py", "test_honest_variations.py")),
}
# mutmut's exit codes of a mutant, as this report names them.
STATUS = {0: "survived", 1: "killed", 3: "killed", 33: "no_tests", 5: "no_tests", 36: "timeout", 24: "timeout",
          -24: "timeout", 152: "timeout", 255: "timeout", -11: "crashed", -9: "crashed", 37: "killed"}
COUNTS = ("mutants", "killed", "timeout", "survived", "no_tests", "crashed", "equivalent", "not_run")
# The commit a staged copy was taken from, written into it.
STAGED_COMMIT = ".staged-commit"


# -- staging ---------------------------------------------------------------------------------


def tracked_files(repo: Path) -> list[str]:
    """The files git tracks in ``repo`` (the working-tree versions are copied)."""
    out = subprocess.run(["git", "ls-files", "-z"], cwd=repo, capture_output=True, check=True).stdout
    return [p for p in out.decode().split("\0") if p and (repo / p).is_file()]


def mutmut_config(files: list[str], deselect: list[str]) -> str:
    """The ``[tool.mutmut]`` table of the staged copy."""
    selection = FAST_SELECTION + [f"--deselect={node}" for node in deselect]
    return "\n".join([
        "", "[tool.mutmut]",
        'source_paths = ["autograder/", "grasplab/"]',
        f"only_mutate = {json.dumps(files)}",
        f"also_copy = {json.dumps(ALSO_COPY)}",
        f"pytest_add_cli_args_test_selection = {json.dumps(selection)}",
        # The clean run is this script's own (failing_tests, which also names what to deselect): mutmut's would
        # run the same tests again and only say that one failed.
        'pytest_add_cli_args_clean_run = ["--collect-only"]',
        # mutmut's limit is 2 * multiplier * (tests' call time + constant) CPU seconds. Its default constant (1 s)
        # leaves no room for fixtures (their setup is not in the call time) and for the threads of OSMesa and
        # MuJoCo, whose CPU time adds up: mutants were "timeouts" after 15 s of fixture setup.
        "timeout_constant = 30.0", "timeout_multiplier = 5.0",
        "use_git_change_detection = false", "",
    ])


def stage(work: Path) -> Path:
    """A copy of the tracked files under ``work/stage`` with ``grasplab`` (and its assets) at the top."""
    root = work / "stage"
    if root.exists():
        shutil.rmtree(root)
    for rel in tracked_files(REPO):
        target = root / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, target)
    shutil.copytree(root / "source" / "grasplab", root / "grasplab")
    shutil.copytree(root / "assets", root / "grasplab" / "assets")
    (root / STAGED_COMMIT).write_text(commit_of(REPO), encoding="utf-8")
    return root


def staged_commit(root: Path) -> str:
    """The commit the staged copy was taken from (its working tree may have had changes on top), which a run
    reports even when the repository has moved on while it ran."""
    marker = root / STAGED_COMMIT
    return marker.read_text(encoding="utf-8").strip() if marker.is_file() else commit_of(REPO)


def prepare_mutants_dir(root: Path) -> None:
    """``mutants/source/grasplab`` points at the mutated ``mutants/grasplab``: tests read source/ files by path,
    and mutmut puts ``mutants/source`` first on sys.path, so an unmutated copy there would shadow the mutants."""
    link = root / "mutants" / "source" / "grasplab"
    link.parent.mkdir(parents=True, exist_ok=True)
    if not link.is_symlink():
        link.symlink_to(Path("..") / "grasplab")


def env() -> dict[str, str]:
    """The environment of every test run: OSMesa, and no PYTHONPATH that could reach the unmutated tree."""
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MUTANT_UNDER_TEST")}
    # mutmut forks every mutant's test run from a process that has already rendered and run numpy. Threads of
    # OSMesa's llvmpipe or of a BLAS pool do not survive a fork, and a lock one of them held hangs the child (it
    # was seen: children stuck in mujoco's Renderer() until their time limit). No helper threads, no such locks.
    return dict(clean, MUJOCO_GL="osmesa", LP_NUM_THREADS="0", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
                MKL_NUM_THREADS="1")


def failing_tests(cwd: Path, args: list[str], timeout_s: float) -> list[str]:
    """Node ids that fail (or error) in ``cwd`` with no mutant switched on."""
    report = cwd / ".mutation-clean.xml"
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={report}", *args],
                   cwd=cwd, env=env(), capture_output=True, text=True, timeout=timeout_s)
    return junit_failures(report.read_text(encoding="utf-8")) if report.exists() else []


def junit_failures(xml: str) -> list[str]:
    """``file::name`` of every failed or erroring test case of a JUnit report."""
    import xml.etree.ElementTree as ET

    ids = []
    for case in ET.fromstring(xml).iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            path = case.get("classname", "").replace(".", "/") + ".py"
            ids.append(f"{path}::{case.get('name')}")
    return ids


# -- fast lane: mutmut -----------------------------------------------------------------------


GENERATE = """
import os, sys
from mutmut.__main__ import copy_also_copy_files, copy_src_dir, create_mutants
from mutmut.configuration import config
from mutmut.mutation.trampoline import set_mutant_under_test
set_mutant_under_test("mutant_generation")
config()
os.makedirs("mutants", exist_ok=True)
copy_src_dir()
copy_also_copy_files()
create_mutants(int(sys.argv[1]))
"""


def configure(root: Path, files: list[str], deselect: list[str]) -> None:
    """Write the ``[tool.mutmut]`` table into the staged ``pyproject.toml``."""
    pyproject = root / "pyproject.toml"
    base = pyproject.read_text(encoding="utf-8").split("\n[tool.mutmut]")[0]
    pyproject.write_text(base + mutmut_config(files, deselect), encoding="utf-8")


def generate(root: Path, files: list[str], jobs: int) -> None:
    """Let mutmut write its ``mutants/`` folder (the same steps ``mutmut run`` starts with), without testing."""
    configure(root, files, [])
    subprocess.run([sys.executable, "-c", GENERATE, str(jobs)], cwd=root, env=env(), check=True,
                   capture_output=True)
    prepare_mutants_dir(root)


def sampled(root: Path, files: list[str], every: int) -> list[str]:
    """Every ``every``-th mutant of each file, in mutmut's own order: a sample spread over every function."""
    names = []
    for file in files:
        meta = json.loads((root / "mutants" / f"{file}.meta").read_text(encoding="utf-8"))
        names += list(meta["exit_code_by_key"])[::every]
    return names


def mutant_defs(path: Path) -> dict[str, str]:
    """The source of each mutant's function in mutmut's mutated copy of a file, by its name (``x_f__mutmut_3``)."""
    import ast

    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()  # once: ast.get_source_segment splits the whole file again for every function
    return {node.name: "\n".join(lines[node.lineno - 1:node.end_lineno]) for node in ast.walk(ast.parse(text))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and "__mutmut_" in node.name}


def recheck_plan(previous: Path, root: Path, files: list[str], sample: int,
                 settled: frozenset[str] = frozenset()) -> tuple[list[str], dict[str, dict]]:
    """The mutants to test again after the tests changed, and the results carried over from an earlier run.

    ``previous`` is the staged copy of the earlier run. A mutant whose mutated function reads the same in both
    copies is the same mutant: killed then, it is carried over (added tests kill at least what the old ones did;
    tests taken away would need a full run); survived, timed out or reached by no test, it runs again; never run,
    it stays unrun, so that both runs measure the same mutants. A mutant of a function whose code changed since
    (it has another number or another text) runs again if the new sample holds it. A survivor named in ``settled``
    (judged equivalent since) is not run again: its earlier result is carried over, and it is counted as
    equivalent."""
    rerun, carried = [], {}
    for file in files:
        before = meta_results(previous, file)
        old, new = mutant_defs(previous / "mutants" / file), mutant_defs(root / "mutants" / file)
        in_sample = set(sampled(root, [file], sample))
        for name in meta_results(root, file):  # by name, not by place in the sample: a change above shifts places
            short = name.rpartition(".")[2]
            same = short in old and old[short] == new.get(short)
            status = before.get(name, {}).get("status", "not_run") if same else "changed"
            if status == "killed" or (name in settled and status not in ("not_run", "changed")):
                carried[name] = before[name]
            elif status not in ("not_run", "changed") or (status == "changed" and name in in_sample):
                rerun.append(name)
    return rerun, carried


def settled_survivors(previous: Path, files: list[str]) -> frozenset[str]:
    """The mutants that survived in the staged copy ``previous`` and are listed as equivalent now."""
    equivalent = load_equivalent()
    left = [(n, f) for f in files for n, r in meta_results(previous, f).items() if r["status"] not in
            ("killed", "not_run")]
    diff_of = diffs(previous, left) if left else {}
    return frozenset(n for n, _ in left if equivalence_key(n, diff_of[n]) in equivalent)


def run_fast(root: Path, files: list[str], jobs: int, deselect: list[str], sample: int = 1,
             names: list[str] | None = None) -> float:
    """``mutmut run`` over ``files`` (or every ``sample``-th mutant of them, or ``names``) in the staged copy; its
    wall time."""
    configure(root, files, deselect)
    start = time.perf_counter()
    log = root / "mutmut-run.log"
    if names is None:
        names = sampled(root, files, sample) if sample > 1 else []
    elif not names:
        return 0.0
    with log.open("w", encoding="utf-8") as out:
        proc = subprocess.run(["mutmut", "run", "--max-children", str(jobs), *names], cwd=root, env=env(),
                              stdout=out, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        tail = log.read_text(encoding="utf-8")[-3000:]
        raise SystemExit(f"mutmut run failed ({proc.returncode}); end of {log}:\n{tail}")
    return time.perf_counter() - start


def meta_results(root: Path, file: str) -> dict[str, dict]:
    """Each mutant of ``file``: its mutmut status and the first line it changes."""
    meta = json.loads((root / "mutants" / f"{file}.meta").read_text(encoding="utf-8"))
    spans = meta.get("source_span_by_key", {})
    return {name: {"status": STATUS.get(code, "crashed") if code is not None else "not_run",
                   "line": (spans.get(name) or [0])[0]}
            for name, code in meta["exit_code_by_key"].items()}


DIFF_SCRIPT = """
import json, sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
names = json.load(sys.stdin)
print(json.dumps({n: get_diff_for_mutant(n, path=p) for n, p in names}))
"""


def diffs(root: Path, names: list[tuple[str, str]]) -> dict[str, str]:
    """mutmut's diff of each (mutant, file), read in the staged copy."""
    if not names:
        return {}
    proc = subprocess.run([sys.executable, "-c", DIFF_SCRIPT], cwd=root, env=env(), input=json.dumps(names),
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)


def changed_lines(diff: str) -> str:
    """Only the removed and added lines of a unified diff, without the file headers."""
    keep = [ln for ln in diff.splitlines() if ln[:1] in "+-" and not ln.startswith(("+++", "---"))]
    return "\n".join(keep)


def equivalence_key(name: str, diff: str) -> str:
    """``module.function:hash`` of a mutant, unchanged when lines above it move."""
    function = name.partition("__mutmut_")[0]
    return f"{function}:{hashlib.sha1(changed_lines(diff).encode()).hexdigest()[:10]}"


def load_equivalent(path: Path = EQUIVALENT_FILE) -> dict[str, str]:
    """key -> reason, from lines ``<key>  <reason>`` (``#`` starts a comment)."""
    if not path.exists():
        return {}
    marked = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        key, _, reason = line.strip().partition(" ")
        if key and not key.startswith("#"):
            marked[key] = reason.strip()
    return marked


# -- whole lane: slow tests included, and calls made in any process a test starts ------------------

# Put on PYTHONPATH (and in the folder the tests call REPO) during the whole lane's stats run: every Python
# process, the kernels and grading workers that tests start included, writes which test reached which function.
SITECUSTOMIZE = """
import os

if os.environ.get("MUTANT_UNDER_TEST") == "stats" and os.environ.get("MUTATION_HITS_DIR"):
    from mutmut.mutation import trampoline as _trampoline

    _seen = set()
    _hits = os.path.join(os.environ["MUTATION_HITS_DIR"], f"{os.getpid()}.tsv")

    def _record(name, caller=None):
        test = os.environ.get("MUTATION_TEST_ID", "")
        if test and (test, name) not in _seen:
            _seen.add((test, name))
            with open(_hits, "a", encoding="utf-8") as out:
                out.write(f"{test}\\t{name}\\n")

    _trampoline.record_trampoline_hit = _record
"""
PLUGIN = """
import os

import pytest


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    os.environ["MUTATION_TEST_ID"] = item.nodeid
"""


def whole_copy(root: Path, work: Path) -> Path:
    """A second copy of the mutated tree for the whole lane, with the hit recorders in it."""
    target = work / "whole"
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(root / "mutants", target, symlinks=True,
                    ignore=shutil.ignore_patterns("*.meta", "mutmut-stats.json", "__pycache__"))
    (target / "sitecustomize.py").write_text(SITECUSTOMIZE, encoding="utf-8")
    (target / "mutation_hits.py").write_text(PLUGIN, encoding="utf-8")
    (target / ".hits").mkdir()
    return target


def junit_cases(xml: str) -> dict[str, tuple[bool, float]]:
    """``file::name`` -> (passed, seconds) of every test case of a JUnit report."""
    import xml.etree.ElementTree as ET

    cases = {}
    for case in ET.fromstring(xml).iter("testcase"):
        node = case.get("classname", "").replace(".", "/") + ".py::" + (case.get("name") or "")
        bad = any(case.find(tag) is not None for tag in ("failure", "error", "skipped"))
        cases[node] = (not bad, float(case.get("time") or 0))
    return cases


def whole_stats(tree: Path, tests: list[str]) -> tuple[dict[str, set[str]], dict[str, float], list[str]]:
    """One run of ``tests`` without a mutant: which passing test reaches which function, the tests' durations,
    and the tests that fail anyway (left out of every mutant's run)."""
    report = tree / ".whole-stats.xml"
    run_env = dict(env(), MUTANT_UNDER_TEST="stats", MUTATION_HITS_DIR=str(tree / ".hits"), PYTHONPATH=str(tree))
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "mutation_hits",
                    "-m", WHOLE_MARKS, f"--junitxml={report}", *tests], cwd=tree, env=run_env,
                   capture_output=True, text=True)
    cases = junit_cases(report.read_text(encoding="utf-8"))
    passed = {node for node, (ok, _) in cases.items() if ok}
    reached: dict[str, set[str]] = {}
    for hits in (tree / ".hits").glob("*.tsv"):
        for line in hits.read_text(encoding="utf-8").splitlines():
            test, _, function = line.partition("\t")
            if test in passed:
                reached.setdefault(function, set()).add(test)
    failing = sorted(node for node, (ok, _) in cases.items() if not ok)
    return reached, {node: t for node, (_, t) in cases.items()}, failing


def whole_status(tree: Path, name: str, tests: list[str], durations: dict[str, float]) -> str:
    """Run ``tests`` (quickest first, stopping at the first failure) with mutant ``name`` switched on."""
    if not tests:
        return "no_tests"
    ordered = sorted(tests, key=lambda t: durations.get(t, 0))
    timeout_s = 60 + 5 * sum(durations.get(t, 0) for t in tests)
    args = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *ordered]
    try:
        proc = subprocess.run(args, cwd=tree, env=dict(env(), MUTANT_UNDER_TEST=name, PYTHONPATH=str(tree)),
                              capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return "timeout"
    return {0: "survived", 1: "killed", 3: "killed", 5: "no_tests"}.get(proc.returncode, "crashed")


def whole_lane_stats(root: Path, work: Path, chosen: dict[str, Module]) -> tuple[Path, dict, dict, list]:
    """The whole lane's tree and stats run, kept in ``work/whole-stats.json`` for a later ``--resume``."""
    saved = work / "whole-stats.json"
    tree = work / "whole"
    tests = sorted({test_file(t) for mod in chosen.values() for t in mod.tests})
    if saved.exists() and tree.is_dir():
        data = json.loads(saved.read_text(encoding="utf-8"))
        if data["tests"] == tests:
            return tree, {f: set(t) for f, t in data["reached"].items()}, data["durations"], data["failing"]
    tree = whole_copy(root, work)
    reached, durations, failing = whole_stats(tree, tests)
    saved.write_text(json.dumps({"tests": tests, "reached": {f: sorted(t) for f, t in reached.items()},
                                 "durations": durations, "failing": failing}), encoding="utf-8")
    print(f"whole lane: {len(reached)} functions reached; failing without a mutant: {failing}", file=sys.stderr,
          flush=True)
    return tree, reached, durations, failing


def run_whole(root: Path, work: Path, chosen: dict[str, Module], names: list[str], jobs: int) -> tuple[dict, list]:
    """The whole lane's status of each of ``names`` (fast-lane survivors), and the tests it left out."""
    from concurrent.futures import ThreadPoolExecutor

    tree, reached, durations, failing = whole_lane_stats(root, work, chosen)

    def one(name: str) -> str:
        status = whole_status(tree, name, sorted(reached.get(name.partition("__mutmut_")[0], ())), durations)
        print(f"whole {name}: {status}", file=sys.stderr, flush=True)
        return status

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return dict(zip(names, pool.map(one, names), strict=True)), failing


# -- report ----------------------------------------------------------------------------------


def count(statuses: list[str], equivalent: int) -> dict:
    """The counts of one lane of one module, and its kill rate."""
    c = {k: statuses.count(k) for k in COUNTS}
    c["mutants"], c["equivalent"] = len(statuses), equivalent
    judged = len(statuses) - equivalent - c["not_run"]  # a run still going reports what it has checked
    # A timeout is not a kill here: a test run can hang for reasons of its own (a forked child stuck on a lock),
    # so counting it would raise the rate without evidence. Timeouts are listed with the survivors instead.
    c["kill_rate"] = round(c["killed"] / judged, 4) if judged else None
    return c


def real_path(file: str) -> str:
    """The repository path of a staged file (``grasplab/`` is ``source/grasplab/`` in the repository)."""
    return f"source/{file}" if file.startswith("grasplab/") else file


def survivors_text(results: dict) -> str:
    """One block per surviving mutant: module, file:line, lane(s) it survives, the diff."""
    blocks = []
    for module, data in results["modules"].items():
        for m in data["survivors"]:
            lanes = ",".join(lane for lane in LANES if m.get(lane) not in (None, "killed"))
            mark = f"  EQUIVALENT: {m['equivalent']}" if m.get("equivalent") else ""
            blocks.append(f"== {module}  {real_path(m['file'])}:{m['line']}  {m['name']}  survives: {lanes}"
                          f"  key {m['key']}{mark}\n{changed_lines(m['diff'])}\n")
    return "\n".join(blocks)


def table_rows(results: dict) -> list[str]:
    """The Markdown table of kill rates per module and lane."""
    rows = ["| module | mutants | checked | fast killed | fast timeout | fast survived (no test) | fast kill rate "
            "| whole killed | whole survived | whole kill rate | equivalent |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def rate(x: float | None) -> str:
        return "–" if x is None else f"{100 * x:.1f} %"

    for module, data in results["modules"].items():
        f, w = data["fast"], data.get("whole") or {}
        checked = f["mutants"] - f.get("not_run", 0)
        rows.append(f"| {module} | {f['mutants']} | {checked} | {f['killed']} | {f['timeout']} | "
                    f"{f['survived'] + f['no_tests']} ({f['no_tests']}) | {rate(f['kill_rate'])} | "
                    f"{w.get('killed', '–')} | "
                    f"{(w['survived'] + w['no_tests'] + w['crashed']) if w else '–'} | "
                    f"{rate(w.get('kill_rate'))} | {f['equivalent']} |")
    return rows


def survivor_rows(results: dict) -> list[str]:
    """Each mutant that survives the whole lane, with its reason (equivalent) or the test that would kill it."""
    rows = []
    notes = load_equivalent(REPO / "benchmarks" / "mutation_notes.txt")
    for module, data in results["modules"].items():
        left = [m for m in data["survivors"] if (m.get("whole") or m["fast"]) != "killed"]
        if not left:
            continue
        rows += ["", f"#### {module}", "", "| where | change | equivalent? / test that would kill it |",
                 "|---|---|---|"]
        for m in left:
            change = changed_lines(m["diff"]).replace("|", "\\|").replace("\n", "<br>")
            why = (m.get("equivalent") or notes.get(m["key"]) or notes.get(m["key"].partition(":")[0])
                   or f"(first reading) {hint(m)}")
            rows.append(f"| `{real_path(m['file'])}:{m['line']}` | <code>{change}</code> | {why} |")
    return rows


STRING = re.compile(r"""(?:[rbfu]{0,2})("[^"]*"|'[^']*')""")


def hint(mutant: dict) -> str:
    """A first reading of why a mutant survives, from its diff alone; a note in ``mutation_notes.txt`` overrides it."""
    change = changed_lines(mutant["diff"]).splitlines()
    old = "\n".join(ln[1:] for ln in change if ln.startswith("-"))
    new = "\n".join(ln[1:] for ln in change if ln.startswith("+"))
    if mutant["fast"] == "no_tests" and mutant.get("whole") in (None, "no_tests"):
        return "no test of the lane reaches this function"
    if STRING.sub('""', old) == STRING.sub('""', new):
        return "text only (a message): a test comparing this text would kill it"
    if "strict=True" in old and "strict=True" not in new:
        return "equivalent while both sides have the same length; a test with a record of another length would kill it"
    if re.search(r"raise \w+\(None\)", new):
        return "the error's message is dropped: a test checking the message would kill it"
    rules = [(r"[<>]=?", "boundary or comparison: a test exactly at the limit (a boundary table) would kill it"),
             (r"\b(and|or)\b", "condition: a test where exactly one side holds would kill it"),
             (r"\d", "constant: a test where this value matters (a boundary table) would kill it"),
             (r"None", "a value replaced by None that no test looks at: a test asserting it would kill it")]
    for pattern, why in rules:
        if re.findall(pattern, old) != re.findall(pattern, new):
            return why
    return "a test asserting this function's result for the input it changes would kill it"


def write_docs(results: dict, path: Path = DOCS) -> None:
    """Replace the generated part of ``path`` (between BEGIN and END) with the tables of ``results``."""
    seconds = results.get("run_s", {})
    took = ", ".join(f"{lane} lane {seconds[lane] / 60:.0f} min" for lane in LANES if lane in seconds)
    head = [BEGIN, "", f"Measured on commit `{results['commit'][:10]}`, {results['jobs']} parallel mutants; "
            + (f"{took} (wall)." if took else "a run still in progress."), ""]
    if results.get("runs"):
        head = [BEGIN, "", f"Measured in {len(results['runs'])} runs, {results['jobs']} parallel mutants (a module's "
                "results are from the last run that measured it):", ""]
        for run in results["runs"]:
            kind = "recheck" if "recheck" in run else "pass"
            took = ", ".join(f"{lane} lane {run['run_s'][lane] / 60:.0f} min" for lane in LANES if lane in run["run_s"])
            head.append(f"- {kind} on commit `{run['commit'][:10]}` ({took or 'no time recorded'}, wall): "
                        + ", ".join(run["modules"]))
        head.append("")
    sample = results.get("sample", 1)
    if sample > 1:
        in_sample = sum(-(-d["fast"]["mutants"] // sample) for d in results["modules"].values())  # upper bound
        checked = sum(d["fast"]["mutants"] - d["fast"].get("not_run", 0) for d in results["modules"].values())
        nth = f"{sample}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(sample % 10 if sample > 20 else sample, 'th')}"
        head += [f"Sampled: every {nth} mutant of each file (about {in_sample} mutants); {checked} have a "
                 "fast-lane result in this table. The kill rates are over the checked mutants only.", ""]
    if results.get("deselected"):
        head += ["Deselected (failing without any mutant in the staged copy): "
                 + ", ".join(f"`{d}`" for d in results["deselected"]), ""]
    body = head + table_rows(results) + ["", "### Surviving mutants"] + survivor_rows(results) + ["", END]
    text = path.read_text(encoding="utf-8") if path.exists() else f"# Mutation testing\n\n{BEGIN}\n{END}\n"
    before, _, rest = text.partition(BEGIN)
    _, _, after = rest.partition(END)
    path.write_text(before + "\n".join(body) + after, encoding="utf-8")


def commit_of(repo: Path) -> str:
    """The checked-out commit of ``repo``."""
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True).stdout.strip()


def measure(args: argparse.Namespace, work: Path) -> dict:
    """Both lanes over the chosen modules; the JSON summary."""
    chosen = {m: MODULES[m] for m in args.module.split(",") if m}
    files = [f for mod in chosen.values() for f in mod.files]
    lanes = args.lane.split(",")
    root = work / "stage"
    if not (args.resume and (root / "mutants").is_dir()):
        root = stage(work)
        generate(root, files, args.jobs)
    print("staged copy:", root, file=sys.stderr, flush=True)
    if "whole-stats" in lanes:  # only the whole lane's stats run, e.g. beside a fast lane in another process
        whole_lane_stats(root, work, chosen)
        raise SystemExit(0)
    before = json.loads(args.out.read_text(encoding="utf-8")) if args.resume and args.out.exists() else {}
    run_s = before.get("run_s", {})
    deselect = args.deselect or [d for d in before.get("deselected", []) if not d.startswith("whole lane: ")]
    if "fast" in lanes:
        deselect = deselect or failing_tests(root / "mutants", FAST_SELECTION, 3600)
        print(f"deselected in the fast lane (fail without a mutant): {deselect}", file=sys.stderr, flush=True)
        rerun, carried = (recheck_plan(args.recheck, root, files, args.sample, settled_survivors(args.recheck, files))
                          if args.recheck else (None, {}))
        if args.recheck and args.resume:  # what this staged copy already measured stands
            done = {n for f in files for n, r in meta_results(root, f).items() if r["status"] != "not_run"}
            rechecked_before = [n for n in rerun if n in done]
            rerun = [n for n in rerun if n not in done]
        else:
            rechecked_before = []
        kills = sum(r["status"] == "killed" for r in carried.values())
        if args.recheck:
            print(f"recheck: {len(rerun)} mutants run again, {kills} kills and {len(carried) - kills} equivalent "
                  f"survivors carried over from {args.recheck}",
                  file=sys.stderr, flush=True)
        run_s["fast"] = run_fast(root, files, args.jobs, deselect, args.sample, rerun)
        rechecked = set(rerun or []) | set(carried) | set(rechecked_before)
    else:
        carried, rechecked, kills = {}, set(), 0
    equivalent = load_equivalent()
    per_file = {f: meta_results(root, f) for f in files}
    in_sample = set(sampled(root, files, args.sample))
    for res in per_file.values():  # a mutant outside the sample counts as not run, whatever an earlier run found
        for name, r in res.items():
            r["status"] = r["status"] if name in in_sample or name in rechecked else "not_run"
            if name in carried:
                r["status"] = carried[name]["status"]
    undetected = [(n, f) for f, res in per_file.items() for n, r in res.items() if r["status"] not in
                  ("killed", "not_run")]
    diff_of = diffs(root, undetected)
    commit = staged_commit(root)
    early = partial_results(chosen, per_file, diff_of, equivalent, {}, deselect, args, run_s, commit)
    write_json(args.out, early)
    if args.survivors:
        write_survivors(args.survivors, early)
    whole: dict[str, str] = {}
    if "whole" in lanes:
        start = time.perf_counter()
        names = [n for n, _ in undetected if equivalence_key(n, diff_of[n]) not in equivalent]
        whole, left_out = run_whole(root, work, chosen, names, args.jobs)
        run_s["whole"] = time.perf_counter() - start
        deselect = deselect + [f"whole lane: {node}" for node in left_out]
    results = partial_results(chosen, per_file, diff_of, equivalent, whole, deselect, args, run_s, commit)
    if args.recheck:
        results["recheck"] = {"from": str(args.recheck), "carried_kills": kills,
                              "carried_equivalent": len(carried) - kills}
    if args.survivors:
        write_survivors(args.survivors, results)
    return results


def partial_results(chosen: dict[str, Module], per_file: dict, diff_of: dict[str, str], equivalent: dict[str, str],
                    whole: dict[str, str], deselect: list[str], args: argparse.Namespace, run_s: dict,
                    commit: str) -> dict:
    """The JSON summary from the fast lane's results and whatever the whole lane has measured."""
    modules = {}
    for module, mod in chosen.items():
        fast, whole_lane, survivors, marked = [], [], [], 0
        for file in mod.files:
            for name, r in per_file[file].items():
                fast.append(r["status"])
                if r["status"] in ("killed", "not_run"):
                    whole_lane.append(r["status"])
                    continue
                key = equivalence_key(name, diff_of[name])
                is_equivalent = key in equivalent
                marked += is_equivalent
                w = whole.get(name)
                whole_lane.append(w or r["status"])
                survivors.append({"name": name, "file": file, "line": r["line"], "key": key, "fast": r["status"],
                                  "whole": w, "diff": diff_of[name], "equivalent": equivalent.get(key)})
        modules[module] = {"files": list(mod.files), "whole_lane_tests": [test_file(t) for t in mod.tests],
                           "fast": count(fast, marked), "whole": count(whole_lane, marked) if whole else None,
                           "survivors": survivors}
    return {"commit": commit, "jobs": args.jobs, "sample": args.sample, "run_s": run_s, "deselected": deselect,
            "lanes": {"fast": FAST_SELECTION, "whole": f"-m '{WHOLE_MARKS}' over each module's whole_lane_tests"},
            "modules": modules}


def reclassified(results: dict, equivalent: dict[str, str]) -> dict:
    """``results`` with each survivor's equivalence, and the counts and kill rates, read again from ``equivalent``
    (mutants judged equivalent after the run)."""
    out = json.loads(json.dumps(results))
    for data in out["modules"].values():
        for m in data["survivors"]:
            m["equivalent"] = equivalent.get(m["key"])
        marked = sum(m["equivalent"] is not None for m in data["survivors"])
        for lane in LANES:
            c = data.get(lane)
            if c:
                statuses = [k for k in COUNTS[1:] if k != "equivalent" for _ in range(c.get(k, 0))]
                data[lane] = count(statuses, marked)
    return out


def merged(parts: list[dict]) -> dict:
    """One summary from several runs (a full pass, then rechecks of some modules): a module's results come from
    the last run that measured it; each run's commit, modules and time are kept under ``runs``."""
    out = json.loads(json.dumps(parts[0]))
    out["runs"] = []
    for part in parts:
        out["modules"].update(json.loads(json.dumps(part["modules"])))
        out["runs"].append({"commit": part["commit"], "modules": list(part["modules"]), "run_s": part.get("run_s", {}),
                            **({"recheck": part["recheck"]} if "recheck" in part else {})})
    out["commit"] = parts[-1]["commit"]
    out["deselected"] = sorted({d for part in parts for d in part.get("deselected", [])})
    return out


def write_json(path: Path, results: dict) -> None:
    """The JSON summary (written after the fast lane, and again after the whole lane)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    print(f"written to {path}", file=sys.stderr, flush=True)


def write_survivors(path: Path, results: dict) -> None:
    """The survivors file: every mutant no lane has killed yet."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(survivors_text(results), encoding="utf-8")
    print(f"survivors: {path}", file=sys.stderr, flush=True)


def summary(results: dict) -> str:
    """One line per module and lane."""
    lines = []
    for module, data in results["modules"].items():
        for lane in LANES:
            c = data.get(lane)
            if c:
                lines.append(f"{module + ' ' + lane:<28} {c['mutants']:>5} mutants  checked "
                             f"{c['mutants'] - c.get('not_run', 0):>5}  killed {c['killed']:>5}  "
                             f"timeout {c['timeout']:>3}  survived {c['survived'] + c['no_tests']:>4}  "
                             f"kill rate {c['kill_rate'] if c['kill_rate'] is not None else '-'}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="where the JSON goes")
    parser.add_argument("--module", default=",".join(MODULES), help=f"comma-separated of {', '.join(MODULES)}")
    parser.add_argument("--lane", default=",".join(LANES),
                        help="fast, whole or both (whole re-runs fast survivors); whole-stats: its stats run only; "
                             "snapshot (with --resume): only report what a run in --work has measured so far")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2, help="mutants tested at once")
    parser.add_argument("--work", type=Path, help="where the staged copy goes (default: a temporary directory)")
    parser.add_argument("--survivors", type=Path, help="also write the surviving mutants, readable, here")
    parser.add_argument("--write-docs", action="store_true", help=f"regenerate the tables of {DOCS.name}")
    parser.add_argument("--deselect", action="append", default=[],
                        help="a test that fails without a mutant (repeatable); skips the fast lane's clean check")
    parser.add_argument("--sample", type=int, default=1,
                        help="test only every N-th mutant of each file (the rest stay 'not_run'); default all")
    parser.add_argument("--resume", action="store_true",
                        help="reuse the staged copy in --work (and its results): e.g. --lane whole after --lane fast")
    parser.add_argument("--from-json", type=Path, action="append", default=[],
                        help="no run: take the results from this JSON (repeatable: a module's results come from the "
                             "last file that has it); equivalence is read again from the equivalents file")
    parser.add_argument("--recheck", type=Path, metavar="STAGE",
                        help="after adding tests: the staged copy (WORK/stage) of an earlier fast lane; its kills in "
                             "unchanged files are carried over and only the rest of the sample runs again")
    args = parser.parse_args(argv)
    unknown = set(args.module.split(",")) - set(MODULES) - {""}
    if unknown:
        parser.error(f"unknown module(s) {sorted(unknown)}; choose from {', '.join(MODULES)}")
    if not args.from_json and not args.out:
        parser.error("--out is required unless --from-json is given")
    if args.from_json:
        parts = [json.loads(p.read_text(encoding="utf-8")) for p in args.from_json]
        results = reclassified(merged(parts) if len(parts) > 1 else parts[0], load_equivalent())
        if args.out:
            write_json(args.out, results)
    else:
        work = args.work or Path(tempfile.mkdtemp(prefix="mutation-"))
        results = measure(args, work)
        write_json(args.out, results)
    if args.write_docs:
        write_docs(results)
    print(summary(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
