"""The robustness study of the reference solutions: at least 1000 randomized picks, on every core.

Approaches (the main lab's top grasp, side grasps from +x and +y, and the synthesized best
grasp) times shapes (box, cylinder, capsule) times friction bands, each trial classified as a
success or one of the failure modes of :mod:`grasplab.sweep`. It is never part of grading.
"""

from __future__ import annotations

from concurrent.futures import Executor

from autograder.assignments.lab07_01 import reference
from autograder.assignments.lab07_01_extensions import reference as reference_ext
from grasplab import sweep
from grasplab.sweep import TrialResult


def _use_reference() -> None:
    sweep.set_tools(controller_cls=reference.GripperController, execute_grasp=reference_ext.execute_grasp,
                    generate_candidates=reference_ext.generate_candidates, rank_grasps=reference_ext.rank_grasps)


def reference_trial(spec: sweep.TrialSpec) -> TrialResult:
    """One trial of the reference, in any process (a Dask worker included): it names the reference's tools first."""
    _use_reference()
    return sweep.pick_trial(spec)


def reference_sweep(trials_per_group: int = 28, seed: int = 0, *, workers: int | None = None,
                    progress: bool = False, executor: Executor | None = None) -> list[TrialResult]:
    """Run the reference's picks on ``4 * 3 * 3 * trials_per_group`` trials (1008 by default), on ``workers`` local
    processes or on an ``executor`` (a Dask cluster's, say)."""
    _use_reference()
    trial = sweep.pick_trial if executor is None else reference_trial
    return sweep.run_sweep(trial, sweep.make_specs(trials_per_group, seed), workers=workers, progress=progress,
                           executor=executor)
