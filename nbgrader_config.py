"""nbgrader configuration of the Lab 07-01 course; every nbgrader command works from this folder.

``GRASPLAB_COURSE_ROOT`` moves the course's working files (gradebook, submitted, autograded,
feedback, release) to another folder, e.g. a scratch copy; the source notebooks stay here.

``nbgrader autograde`` and formgrader's Autograde button grade through the sandboxed, judged
pipeline: :class:`autograder.engine.nbgrader_grade.SandboxedGrade` stands where nbgrader's
in-kernel ``Execute`` stood. ``GRASPLAB_IN_KERNEL_CHECKS=1`` brings back nbgrader's own
in-kernel execution, for debugging the course only (it says so when it runs).
"""

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent
c = get_config()  # noqa: F821 - provided by nbgrader when it loads this file

c.CourseDirectory.course_id = "lab07"
c.CourseDirectory.root = os.environ.get("GRASPLAB_COURSE_ROOT", str(REPO))
c.CourseDirectory.source_directory = str(REPO / "notebooks")
c.CourseDirectory.release_directory = "release"
c.CourseDirectory.ignore = [".ipynb_checkpoints", "*.pyc", "__pycache__"]

c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE\nraise NotImplementedError()"}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"
c.ExecutePreprocessor.timeout = 300  # s per cell
c.Execute.interrupt_on_timeout = True

# Hidden tests import the instructor-only package `autograder` from this folder.
_paths = [str(REPO)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
os.environ["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(_paths))

sys.path.insert(0, str(REPO))
from autograder.core.secret import secret_source  # noqa: E402
from autograder.engine import inkernel  # noqa: E402

if inkernel.enabled():
    if not os.environ.get("_GRASPLAB_INKERNEL_WARNED"):
        os.environ["_GRASPLAB_INKERNEL_WARNED"] = "1"  # nbgrader reads this file several times
        print(f"grasplab: {inkernel.FLAG}=1, so nbgrader runs the hidden checks in the student's kernel, "
              "unsandboxed. Use this to debug the course only, never to grade a class.", file=sys.stderr)
else:
    from nbconvert.preprocessors import ClearMetadataPreprocessor  # noqa: E402
    from nbgrader.preprocessors import (  # noqa: E402
        AssignLatePenalties,
        CheckCellMetadata,
        IgnorePattern,
        LimitOutput,
        SaveAutoGrades,
    )

    from autograder.engine.nbgrader_grade import SandboxedGrade  # noqa: E402

    c.Autograde.autograde_preprocessors = [SandboxedGrade, IgnorePattern, ClearMetadataPreprocessor, LimitOutput,
                                           SaveAutoGrades, AssignLatePenalties, CheckCellMetadata]

if secret_source() == "development" and not os.environ.get("_GRASPLAB_WARNED"):
    os.environ["_GRASPLAB_WARNED"] = "1"  # nbgrader reads this file several times
    print(
        "grasplab: no course secret set, so hidden cases come from the public development secret. "
        "Set GRASPLAB_COURSE_SECRET or write ~/.config/grasplab/course_secret before grading a class.",
        file=sys.stderr,
    )
