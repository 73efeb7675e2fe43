"""benchmarks/mutation.py without running mutmut: its modules exist, and its reading and writing of results hold."""

from __future__ import annotations

import importlib.util
import json
import sys

import pytest

from helpers import REPO


@pytest.fixture(scope="module")
def mutation():
    spec = importlib.util.spec_from_file_location("mutation_bench", REPO / "benchmarks" / "mutation.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up
    spec.loader.exec_module(module)
    return module


def test_every_module_and_test_file_exists(mutation):
    """Does each mutated file exist (grasplab under its staged name), and each whole-lane test file, once under
    tests/?"""
    for name, mod in mutation.MODULES.items():
        for file in mod.files:
            real = REPO / "source" / file if file.startswith("grasplab/") else REPO / file
            assert real.is_file(), (name, file)
        for test in mod.tests:
            assert (REPO / mutation.test_file(test)).is_file(), (name, test)


def test_the_equivalence_key_ignores_line_numbers(mutation):
    """Is a mutant's key the same when the lines above it move, and different for another change?"""
    one = "--- a\n+++ a\n@@ -3,2 +3,2 @@\n def f():\n-    return x < 1\n+    return x <= 1"
    moved = one.replace("@@ -3,2 +3,2 @@", "@@ -9,2 +9,2 @@")
    other = one.replace("<= 1", "< 2")
    name = "autograder.engine.intake.x_f__mutmut_3"
    assert mutation.equivalence_key(name, one) == mutation.equivalence_key("autograder.engine.intake.x_f__mutmut_7",
                                                                           moved)
    assert mutation.equivalence_key(name, one) != mutation.equivalence_key(name, other)
    assert mutation.changed_lines(one) == "-    return x < 1\n+    return x <= 1"


def test_junit_cases_and_failures(mutation):
    """Are failed, erroring and skipped cases told apart from passing ones, with their node ids?"""
    xml = ('<testsuites><testsuite><testcase classname="tests.test_a" name="test_ok[x-1]" time="0.5"/>'
           '<testcase classname="tests.test_a" name="test_bad" time="1"><failure message="no"/></testcase>'
           '<testcase classname="tests.test_b" name="test_err" time="2"><error message="no"/></testcase>'
           '</testsuite></testsuites>')
    assert mutation.junit_failures(xml) == ["tests/test_a.py::test_bad", "tests/test_b.py::test_err"]
    assert mutation.junit_cases(xml)["tests/test_a.py::test_ok[x-1]"] == (True, 0.5)


def test_counts_and_kill_rate(mutation):
    """Is the kill rate killed / (mutants - equivalent), with a timeout and no test both counted as surviving?"""
    c = mutation.count(["killed", "killed", "timeout", "survived", "no_tests"], equivalent=1)
    assert (c["mutants"], c["killed"], c["timeout"], c["survived"], c["no_tests"]) == (5, 2, 1, 1, 1)
    assert c["kill_rate"] == 0.5
    assert mutation.count([], equivalent=0)["kill_rate"] is None


def test_a_run_reports_the_commit_it_staged_not_the_one_checked_out_later(mutation, tmp_path):
    """Does a run name the commit its staged copy was taken from (written into the copy), even after the repository
    has moved on; and, for a copy without that record, the repository's current commit?"""
    (tmp_path / ".staged-commit").write_text("0123456789abcdef0123456789abcdef01234567\n", encoding="utf-8")
    assert mutation.staged_commit(tmp_path) == "0123456789abcdef0123456789abcdef01234567"
    head = mutation.commit_of(REPO)
    assert len(head) == 40 and head != "0123456789abcdef0123456789abcdef01234567"
    assert mutation.staged_commit(tmp_path / "elsewhere") == head


def test_docs_tables_are_replaced_between_the_markers(mutation, tmp_path):
    """Does --write-docs rewrite only the generated part of the page?"""
    survivor = {"name": "grasplab.export.x_f__mutmut_1", "file": "grasplab/export.py", "line": 7, "key": "k",
                "fast": "survived", "whole": "survived", "diff": "-a | b\n+a & b", "equivalent": None}
    lane = mutation.count(["killed", "survived"], equivalent=0)
    results = {"commit": "0123456789abcdef", "jobs": 2, "run_s": {"fast": 60, "whole": 120}, "deselected": [],
               "modules": {"export": {"fast": lane, "whole": lane, "survivors": [survivor]}}}
    page = tmp_path / "mutation.md"
    page.write_text(f"# Title\n\nprose\n\n{mutation.BEGIN}\nold\n{mutation.END}\n\nafter\n", encoding="utf-8")
    mutation.write_docs(json.loads(json.dumps(results)), page)
    text = page.read_text(encoding="utf-8")
    assert text.startswith("# Title\n\nprose\n\n") and text.endswith("\n\nafter\n") and "old" not in text
    assert "| export | 2 | 2 | 1 |" in text and "50.0 %" in text and "`source/grasplab/export.py:7`" in text
    assert "a \\| b" in text, "a | in a diff must not split the table's cell"
    assert "export  source/grasplab/export.py:7" in mutation.survivors_text(results)


def _stage(root, code: dict[str, str], codes: dict[str, dict[str, int | None]]):
    """A fake staged copy: each file's mutated code and its mutants' mutmut exit codes."""
    for file, text in code.items():
        path = root / "mutants" / file
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        (root / "mutants" / f"{file}.meta").write_text(json.dumps({"exit_code_by_key": codes[file]}))
    return root


def test_a_recheck_carries_kills_of_unchanged_mutants_and_reruns_the_rest(mutation, tmp_path):
    """After tests are added, is the earlier kill of a mutant whose mutated function reads the same carried over,
    its survivors and timeouts run again and its unrun mutants left unrun, and a mutant whose function changed run
    again?"""
    def code(g_body: str) -> str:
        defs = [f"def x_f__mutmut_{i}():\n    return {i}\n" for i in range(1, 5)]
        defs += [f"def x_g__mutmut_{i}():\n    return {g_body}\n" for i in (1, 2)]
        return "\n".join(defs)

    earlier = {"a.py": {"a.x_f__mutmut_1": 1, "a.x_f__mutmut_2": 0, "a.x_f__mutmut_3": 36, "a.x_f__mutmut_4": None,
                        "a.x_g__mutmut_1": 1, "a.x_g__mutmut_2": None}}
    fresh = {"a.py": dict.fromkeys(earlier["a.py"])}
    before = _stage(tmp_path / "before", {"a.py": code("'old'")}, earlier)
    after = _stage(tmp_path / "after", {"a.py": code("'new'")}, fresh)
    rerun, carried = mutation.recheck_plan(before, after, ["a.py"], 1)
    assert set(carried) == {"a.x_f__mutmut_1"}
    assert rerun == ["a.x_f__mutmut_2", "a.x_f__mutmut_3", "a.x_g__mutmut_1", "a.x_g__mutmut_2"]
    # with a sample of every 2nd mutant: a mutant checked before runs again even where the sample's places moved
    # (f2), and of a changed function only those in the new sample run (g1)
    rerun, carried = mutation.recheck_plan(before, after, ["a.py"], 2)
    assert set(carried) == {"a.x_f__mutmut_1"}
    assert rerun == ["a.x_f__mutmut_2", "a.x_f__mutmut_3", "a.x_g__mutmut_1"]
    # a survivor judged equivalent since is not run again and keeps its result; a changed function's mutant runs
    rerun, carried = mutation.recheck_plan(before, after, ["a.py"], 1,
                                           frozenset({"a.x_f__mutmut_2", "a.x_g__mutmut_2"}))
    assert carried == {"a.x_f__mutmut_1": {"status": "killed", "line": 0},
                       "a.x_f__mutmut_2": {"status": "survived", "line": 0}}
    assert rerun == ["a.x_f__mutmut_3", "a.x_g__mutmut_1", "a.x_g__mutmut_2"]


def _summary(commit: str, modules: dict) -> dict:
    return {"commit": commit, "jobs": 2, "sample": 1, "run_s": {"fast": 60.0}, "deselected": [], "modules": modules}


def _module(statuses: list[str], survivors: list[dict]) -> dict:
    return {"files": ["a.py"], "fast": {**dict.fromkeys(("mutants", "killed", "timeout", "survived", "no_tests",
                                                         "crashed", "equivalent", "not_run"), 0),
                                        **{k: statuses.count(k) for k in set(statuses)}, "mutants": len(statuses)},
            "survivors": survivors}


def test_a_summary_is_read_again_with_mutants_judged_equivalent_since(mutation):
    """When a survivor is judged equivalent after its run, does reading the JSON again mark it, and count the kill
    rate without it: 3 killed of 5, one survivor and one timeout, is 60 %, and 75 % once the survivor is
    equivalent?"""
    survivors = [{"key": "a.x_f:0000000001", "fast": "survived", "equivalent": None},
                 {"key": "a.x_f:0000000002", "fast": "timeout", "equivalent": None}]
    results = _summary("c1", {"m": _module(["killed"] * 3 + ["survived", "timeout"], survivors)})
    assert mutation.reclassified(results, {})["modules"]["m"]["fast"]["kill_rate"] == 0.6
    again = mutation.reclassified(results, {"a.x_f:0000000001": "the same either way"})
    assert again["modules"]["m"]["fast"]["kill_rate"] == 0.75 and again["modules"]["m"]["fast"]["equivalent"] == 1
    assert [m["equivalent"] for m in again["modules"]["m"]["survivors"]] == ["the same either way", None]
    assert results["modules"]["m"]["survivors"][0]["equivalent"] is None  # the input is left as it was


def test_a_recheck_replaces_the_full_pass_for_the_modules_it_measured(mutation, tmp_path):
    """Does merging a full pass with a later recheck of one module take that module from the recheck, keep the others
    from the full pass, record both runs' commits and modules, and name both runs in the docs?"""
    full = _summary("c1", {"m": _module(["survived"], []), "n": _module(["killed"], [])})
    recheck = {**_summary("c2", {"m": _module(["killed"], [])}), "recheck": {"from": "s", "carried_kills": 0}}
    out = mutation.merged([full, recheck])
    assert out["modules"]["m"]["fast"]["killed"] == 1 and out["modules"]["n"]["fast"]["killed"] == 1
    assert [(r["commit"], r["modules"]) for r in out["runs"]] == [("c1", ["m", "n"]), ("c2", ["m"])]
    assert out["commit"] == "c2" and full["modules"]["m"]["fast"]["killed"] == 0
    docs = tmp_path / "mutation.md"
    docs.write_text(f"# M\n\n{mutation.BEGIN}\n{mutation.END}\n", encoding="utf-8")
    mutation.write_docs(mutation.reclassified(out, {}), docs)
    runs = "- pass on commit `c1` (fast lane 1 min, wall): m, n\n- recheck on commit `c2` (fast lane 1 min, wall): m\n"
    assert runs in docs.read_text(encoding="utf-8")
