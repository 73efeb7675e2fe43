"""Side-by-side speed measurements of Lab 07-01, reported as ratios from one run on one machine.

    python benchmarks/bench.py --out bench.json [--quick] [--repeat 3] [--only pick,grading]

Sections (the JSON keys):
- ``pick``: one reference pick trial against the same number of raw ``mj_step`` calls in C;
- ``render``: ms per 640x480 frame with OSMesa, and with EGL where this machine has it;
- ``grading``: plain sequential nbgrader against ``python -m autograder grade`` on the same 10
  submissions (the demo class and five mutants), with their scores compared. "Plain" is nbgrader's
  own in-kernel execution of the hidden tests (``GRASPLAB_IN_KERNEL_CHECKS=1`` in nbgrader's
  environment keeps its stock ``Execute`` preprocessor): ``speedup``. The course's
  ``nbgrader autograde`` itself grades through the sandboxed pipeline one submission at a time;
  the batch grader against it is ``speedup_vs_sandboxed_nbgrader``;
  ``dask_overhead`` is ours through a localhost Dask cluster (as many one-thread workers as the
  local pool has processes) over ours on the local pool, per submission (goal: at most 1.15);
  ``physics_ratio`` is ours per submission over the physics a submission costs on its own: the
  steps its graded cells' records logged plus the steps the judge replayed (grader phases
  included), found on one untimed grading of the class and timed in each repetition as a plain
  loop of ``mujoco.mj_step`` calls on the lab's scene with each case's object (goal: at most 3);
- ``grading_extensions``: the same keys but Dask's, on 10 submissions of the extensions (their mutants);
- ``sweep``: reference top-grasp picks over randomized scenes, on every core;
- ``notebook``: executing the instructor notebook top to bottom, and its first cell's imports.

Every timing is repeated (``--repeat``, at least 3 for a real run) and reported as min, median
and max; the headline number is the median. ``--quick`` shrinks every section so that it runs in
about a minute; its numbers only show that the benchmark works.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.environ.setdefault("MUJOCO_GL", "osmesa")  # before mujoco is imported

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from autograder.engine.inkernel import FLAG as IN_KERNEL  # noqa: E402  (GRASPLAB_IN_KERNEL_CHECKS)

SECTIONS = ("pick", "render", "grading", "grading_extensions", "sweep", "notebook")


def spread(samples: list[float]) -> dict[str, float]:
    """min, median and max of ``samples``."""
    return {"min": min(samples), "median": statistics.median(samples), "max": max(samples), "n": len(samples)}


# -- pick ------------------------------------------------------------------------------------


def pick_trial(seed: int | None, *, time_steps: bool = False) -> tuple[bool, int, float, float]:
    """One reference top-grasp pick with a 1 s hold.

    Returns (lifted, simulation steps, wall seconds of the trial, wall seconds inside mj_step).
    With ``time_steps``, every ``mujoco.mj_step`` call of the trial is timed, so the last number is
    the time the same steps take in C; otherwise it is 0.
    """
    from autograder.assignments.lab07_01 import reference
    from grasplab.scene import load_scene, object_size
    from grasplab.variants import build_variant, sample_variant

    if seed is None:
        model, data = load_scene()
    else:
        model = build_variant(sample_variant(np.random.default_rng(seed)))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
    body = model.body("target_object").id
    in_c = [0.0]
    real_step = mujoco.mj_step

    def timed_step(*args, **kwargs):
        start = time.perf_counter()
        real_step(*args, **kwargs)
        in_c[0] += time.perf_counter() - start

    if time_steps:
        mujoco.mj_step = timed_step
    try:
        start = time.perf_counter()
        pre, grasp, _ = reference.generate_top_grasp(data.xpos[body].copy(), object_size(model))
        controller = reference.GripperController(model, data)
        lifted = reference.execute_pick(controller, pre, grasp)
        elapsed = time.perf_counter() - start
    finally:
        mujoco.mj_step = real_step
    return bool(lifted), int(round(data.time / model.opt.timestep)), elapsed, in_c[0]


def handout_loop(model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> float:
    """Wall seconds of ``steps`` steps the handout's way: one mj_step per Python iteration, checked each time."""
    body = model.body("gripper_base").id
    target = data.xpos[body].copy()
    start = time.perf_counter()
    for _ in range(steps):
        error = target - data.xpos[body]
        data.ctrl[:3] = data.ctrl[:3] + 0.0 * error
        if np.linalg.norm(error) < -1.0:
            break
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def bench_pick(repeat: int) -> dict:
    """Controller overhead: a full pick against the same number of steps run in C."""
    import contextlib
    import io

    from grasplab.scene import load_scene

    trials, raws, handout = [], [], []
    for _ in range(repeat):
        with contextlib.redirect_stdout(io.StringIO()):
            lifted, steps, elapsed, in_c = pick_trial(None, time_steps=True)
        if not lifted:
            raise RuntimeError("the reference pick did not lift the default box")
        # The raw time is that of the trial's own mj_step calls: the same steps, from the same
        # states, in C. The handout's loop is compared on the resting scene, against nstep in C there.
        raws.append(in_c / steps * 1e6)
        trials.append(elapsed / steps * 1e6)
        model, data = load_scene()
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=steps)
        resting = time.perf_counter() - start
        model, data = load_scene()
        handout.append(handout_loop(model, data, steps) / resting)
    ratios = [t / r for t, r in zip(trials, raws, strict=True)]
    return {"raw_step_us": statistics.median(raws), "trial_us_per_step": statistics.median(trials),
            "overhead_ratio": statistics.median(ratios), "steps_per_trial": steps,
            "handout_loop_ratio": statistics.median(handout),
            "raw_step_us_spread": spread(raws), "trial_us_per_step_spread": spread(trials),
            "overhead_ratio_spread": spread(ratios), "handout_loop_ratio_spread": spread(handout)}


# -- render ----------------------------------------------------------------------------------

RENDER_CODE = r"""
import os, sys, time, json
os.environ["MUJOCO_GL"] = sys.argv[1]
import mujoco
from grasplab.scene import load_scene
model, data = load_scene()
frames = int(sys.argv[2])
try:
    with mujoco.Renderer(model, 480, 640) as r:
        r.update_scene(data, camera="front"); r.render()
        times = []
        for _ in range(frames):
            t = time.perf_counter()
            r.update_scene(data, camera="front"); r.render()
            times.append(time.perf_counter() - t)
    print(json.dumps(sorted(times)[len(times) // 2] * 1e3))
except Exception as exc:
    print(json.dumps(None)); print(type(exc).__name__, exc, file=sys.stderr)
"""


def _render_ms(backend: str, frames: int) -> float | None:
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    proc = subprocess.run([sys.executable, "-c", RENDER_CODE, backend, str(frames)], env=env,
                          capture_output=True, text=True, timeout=600)
    try:
        return json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        return None


def bench_render(repeat: int, frames: int) -> dict:
    """ms per 640x480 frame, OSMesa and EGL (None where EGL cannot start)."""
    osmesa = [_render_ms("osmesa", frames) for _ in range(repeat)]
    egl = [_render_ms("egl", frames) for _ in range(repeat)]
    egl_ok = [e for e in egl if e is not None]
    return {"osmesa_ms_per_frame_640x480": statistics.median(osmesa),
            "egl_ms_per_frame_640x480": statistics.median(egl_ok) if egl_ok else None,
            "osmesa_ms_per_frame_640x480_spread": spread(osmesa),
            "egl_ms_per_frame_640x480_spread": spread(egl_ok) if egl_ok else None}


# -- grading ---------------------------------------------------------------------------------


def _assignment(assignment_id: str):
    from autograder.core import registry

    return registry.get(assignment_id)


def _class(directory: Path, size: int, assignment_id: str) -> list[str]:
    lab = _assignment(assignment_id)
    chosen = [*lab.demo_class, *lab.mutants][:size]
    for student in chosen:
        lab.write_submission(student, directory / f"{student.name}.ipynb")
    return [s.name for s in chosen]


def _checked_in_kernel(nb) -> bool:
    """Whether the hidden checks of this autograded notebook ran in its kernel (they announce it on stdout)."""
    return any(o.get("output_type") == "stream" and f"{IN_KERNEL}=1" in o.get("text", "")
               for c in nb.cells for o in c.get("outputs", []))


def _nbgrader_autograde(submissions: Path, work: Path, assignment_id: str, *,
                        in_kernel: bool) -> tuple[float, dict, bool]:
    """Seconds of one sequential ``nbgrader autograde`` of the class, its scores, and whether the hidden
    checks of every autograded notebook ran in the student's kernel.

    ``in_kernel``: nbgrader's own execution of the hidden tests in the student's kernel (plain
    nbgrader, the baseline); otherwise the course's configuration, which grades each submission
    through the sandboxed pipeline.
    """
    import nbformat

    from autograder.engine import course

    lab = _assignment(assignment_id)
    root = course.prepare(work / "course", lab)
    for nb in sorted(submissions.glob("*.ipynb")):
        course.submit(root, nb.stem, nb, lab)
    start = time.perf_counter()
    course.autograde(root, lab, feedback=False, env={IN_KERNEL: "1" if in_kernel else "0"})
    elapsed = time.perf_counter() - start
    scores = {s: sc.criteria for s, sc in course.scores(root, lab).items()}
    graded = [nbformat.read(root / "autograded" / s / lab.id / lab.notebook, as_version=4) for s in scores]
    return elapsed, scores, bool(graded) and all(_checked_in_kernel(nb) for nb in graded)


def _ours(submissions: Path, work: Path, assignment_id: str, *extra: str) -> tuple[float, dict]:
    import csv

    from autograder.engine import gradebook

    lab = _assignment(assignment_id)
    gradebook.ensure_assignment(work / "course", lab)  # the same generate_assignment the nbgrader runs did untimed
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "autograder", "grade", lab.id, "--submissions", str(submissions),
                           "--out", str(work / "out"), "--course", str(work / "course"), *extra],
                          cwd=REPO, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"python -m autograder grade failed:\n{proc.stderr[-3000:]}")
    rows = csv.DictReader((work / "out" / "grades.csv").open())
    return elapsed, {r["student_id"]: {c: float(r[c]) for c in lab.points_by_criterion()} for r in rows}


class Replayed(NamedTuple):
    """One replay the judge ran: its model, the data it started from, and the commands of every step it took (one
    (nu,) row a step, the grader's holds and settles included)."""

    model: mujoco.MjModel
    start: mujoco.MjData
    rows: list


class Physics(NamedTuple):
    """The simulation one class costs: every replay the judge ran, the steps the graded cells' records logged in
    the student's kernel, and the number of submissions (for the means per submission)."""

    replays: list[Replayed]
    logged: int
    submissions: int

    @property
    def replayed_steps(self) -> float:
        """Steps the judge replayed, per submission."""
        return sum(len(r.rows) for r in self.replays) / self.submissions

    @property
    def logged_steps(self) -> float:
        """Steps the graded cells' records logged, per submission."""
        return self.logged / self.submissions


def physics_of(submissions: Path, assignment_id: str) -> Physics:
    """What each submission in ``submissions`` costs in simulation, found on one untimed sandboxed grading of each
    in this process: the steps its records logged (:func:`autograder.core.budget.logged`) and every replay the
    judge ran to score them (each step of one goes through ``autograder.core.replay._Stepper.step``)."""
    import nbformat

    from autograder.core import budget
    from autograder.core import replay as replay_mod
    from autograder.engine import runner, worker
    from autograder.engine.sandbox import Limits

    lab = _assignment(assignment_id)
    logged, replays = [0], []
    real_run, real_init, real_step = runner.run_notebook, replay_mod._Stepper.__init__, replay_mod._Stepper.step

    def run_counted(*args, **kwargs):
        result = real_run(*args, **kwargs)
        logged[0] += sum(budget.logged(e).steps for e in result.evidence.values())
        return result

    def init_noted(self, model, data) -> None:
        real_init(self, model, data)
        self.noted = Replayed(model, copy.copy(data), [])
        replays.append(self.noted)

    def step_noted(self) -> None:
        self.noted.rows.append(self.data.ctrl.copy())
        real_step(self)

    notebooks = sorted(submissions.glob("*.ipynb"))
    runner.run_notebook = run_counted
    replay_mod._Stepper.__init__, replay_mod._Stepper.step = init_noted, step_noted
    try:
        for path in notebooks:
            worker.grade_notebook(lab, path.stem, nbformat.read(path, as_version=4), limits=Limits())
    finally:
        runner.run_notebook = real_run
        replay_mod._Stepper.__init__, replay_mod._Stepper.step = real_init, real_step
    return Physics(replays, logged[0], len(notebooks))


def raw_physics_s(physics: Physics) -> float:
    """Wall seconds per submission of its simulation as a plain loop of ``mujoco.mj_step`` calls (one per Python
    iteration): the judge's replays stepped again from their starts with their commands, timed, and the steps the
    records logged (the student's own run of the same commands) counted at the same mean time per step."""
    elapsed, steps = 0.0, 0
    for rep in physics.replays:
        model, data = rep.model, copy.copy(rep.start)
        start = time.perf_counter()
        for row in rep.rows:
            data.ctrl[:] = row
            mujoco.mj_step(model, data)
        elapsed += time.perf_counter() - start
        steps += len(rep.rows)
    per_step = elapsed / steps if steps else 0.0
    return per_step * (physics.logged + steps) / physics.submissions


class _LocalCluster:
    """``dask scheduler`` and ``workers`` one-thread ``dask worker`` processes on 127.0.0.1 (started untimed)."""

    def __init__(self, base: Path, workers: int) -> None:
        dask = Path(sys.executable).parent / "dask"
        env = dict(os.environ, PYTHONPATH=str(REPO))
        base.mkdir(parents=True, exist_ok=True)
        file = base / "scheduler.json"
        self.processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                            "--scheduler-file", str(file), "--no-dashboard"], env=env,
                                           stdout=subprocess.DEVNULL, stderr=(base / "scheduler.log").open("w"))]
        deadline = time.monotonic() + 60
        while not file.exists():
            if self.processes[0].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"dask scheduler did not start: {(base / 'scheduler.log').read_text()[-2000:]}")
            time.sleep(0.2)
        self.address = json.loads(file.read_text())["address"]
        self.processes += [subprocess.Popen([str(dask), "worker", self.address, "--nthreads", "1", "--resources",
                                             "sandbox=1", "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                            stderr=subprocess.DEVNULL) for _ in range(workers)]
        from distributed import Client

        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(workers, timeout=120)

    def close(self) -> None:
        for process in self.processes[::-1]:
            process.terminate()
            process.wait(30)


def bench_grading(repeat: int, size: int, assignment_id: str = "lab07_01", dask: bool = False) -> dict:
    """Seconds per submission of one class of ``assignment_id``: plain (in-kernel) nbgrader, the sandboxed nbgrader
    autograde, and ours; with ``dask``, ours through a localhost Dask cluster too, at as many workers as the local
    pool (``dask_overhead``: its seconds per submission over the local pool's)."""
    plain, sandboxed, ours, identical, on_dask, raw = [], [], [], True, [], []
    plain_in_kernel, sandboxed_in_kernel = True, False
    with tempfile.TemporaryDirectory(prefix="grasplab-bench-") as tmp:
        submissions = Path(tmp) / "class"
        names = _class(submissions, size, assignment_id)
        physics = physics_of(submissions, assignment_id)
        for i in range(repeat):
            t_plain, s_plain, k_plain = _nbgrader_autograde(submissions, Path(tmp) / f"plain{i}", assignment_id,
                                                            in_kernel=True)
            t_boxed, s_boxed, k_boxed = _nbgrader_autograde(submissions, Path(tmp) / f"sandboxed{i}", assignment_id,
                                                            in_kernel=False)
            plain_in_kernel &= k_plain
            sandboxed_in_kernel |= k_boxed
            t_ours, s_ours = _ours(submissions, Path(tmp) / f"ours{i}", assignment_id)
            if dask:
                cluster = _LocalCluster(Path(tmp) / f"cluster{i}", os.cpu_count() or 1)
                try:
                    t_dask, s_dask = _ours(submissions, Path(tmp) / f"dask{i}", assignment_id, "--scheduler",
                                           cluster.address)
                finally:
                    cluster.close()
                on_dask.append(t_dask / len(names))
                identical &= s_dask == s_ours
            raw.append(raw_physics_s(physics))
            plain.append(t_plain / len(names))
            sandboxed.append(t_boxed / len(names))
            ours.append(t_ours / len(names))
            identical &= s_plain == s_ours == s_boxed and sorted(s_plain) == sorted(names)
    speedups = [p / o for p, o in zip(plain, ours, strict=True)]
    vs_sandboxed = [b / o for b, o in zip(sandboxed, ours, strict=True)]
    ratios = [o / r for o, r in zip(ours, raw, strict=True)]
    extra = {}
    if dask:
        overhead = [d / o for d, o in zip(on_dask, ours, strict=True)]
        extra = {"dask_s_per_submission": statistics.median(on_dask), "dask_overhead": statistics.median(overhead),
                 "dask_s_per_submission_spread": spread(on_dask), "dask_overhead_spread": spread(overhead)}
    return {**extra, "plain_nbgrader_s_per_submission": statistics.median(plain),
            "sandboxed_nbgrader_s_per_submission": statistics.median(sandboxed),
            "ours_s_per_submission": statistics.median(ours), "speedup": statistics.median(speedups),
            "speedup_vs_sandboxed_nbgrader": statistics.median(vs_sandboxed),
            "identical_scores": bool(identical), "submissions": len(names), "workers": os.cpu_count(),
            "plain_nbgrader_in_kernel": bool(plain_in_kernel),
            "sandboxed_nbgrader_in_kernel": bool(sandboxed_in_kernel),
            "plain_nbgrader_s_per_submission_spread": spread(plain),
            "sandboxed_nbgrader_s_per_submission_spread": spread(sandboxed),
            "ours_s_per_submission_spread": spread(ours), "speedup_spread": spread(speedups),
            "speedup_vs_sandboxed_nbgrader_spread": spread(vs_sandboxed),
            "physics_ratio": statistics.median(ratios), "raw_physics_s_per_submission": statistics.median(raw),
            "logged_steps_per_submission": physics.logged_steps,
            "replayed_steps_per_submission": physics.replayed_steps, "physics_ratio_spread": spread(ratios),
            "raw_physics_s_per_submission_spread": spread(raw)}


# -- sweep -----------------------------------------------------------------------------------


def _sweep_trial(seed: int) -> bool:
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        return pick_trial(seed)[0]


def bench_sweep(repeat: int, trials: int) -> dict:
    """Reference picks over randomized scenes on every core: trials per second."""
    rates, successes = [], 0
    workers = os.cpu_count() or 1
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(_sweep_trial, range(workers)))  # start-up and imports are not part of a sweep
        for _ in range(repeat):
            start = time.perf_counter()
            results = list(pool.map(_sweep_trial, range(trials), chunksize=max(1, trials // (8 * workers))))
            rates.append(trials / (time.perf_counter() - start))
            successes = sum(results)
    return {"trials": trials, "trials_per_s": statistics.median(rates), "success_rate": successes / trials,
            "workers": workers, "trials_per_s_spread": spread(rates)}


# -- notebook --------------------------------------------------------------------------------

IMPORT_TIMER = """
import sys, time
code = sys.stdin.read()
start = time.perf_counter()
exec(compile(code, "<first cell imports>", "exec"), {})
print(time.perf_counter() - start)
"""


def first_cell_imports(nb) -> str:
    """The import statements of the notebook's first code cell, as source."""
    import ast

    source = next(c.source for c in nb.cells if c.cell_type == "code")
    tree = ast.parse(source)
    imports = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    return "\n".join(ast.get_source_segment(source, n) for n in imports)


def bench_notebook(repeat: int) -> dict:
    """Executing the instructor notebook (rendering and its in-kernel hidden tests included), and the first cell's
    imports."""
    import nbformat
    from nbclient import NotebookClient

    source = _assignment("lab07_01").source
    runs, imports = [], []
    for _ in range(repeat):
        nb = nbformat.read(source, as_version=4)
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copytree(source.parent, tmp, dirs_exist_ok=True)
            client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": tmp}})
            start = time.perf_counter()
            # The instructor notebook's hidden tests check in its own kernel: debugging the course, by design.
            client.execute(env=dict(os.environ, PYTHONPATH=str(REPO), **{IN_KERNEL: "1"}))
            runs.append(time.perf_counter() - start)
        proc = subprocess.run([sys.executable, "-c", IMPORT_TIMER], input=first_cell_imports(nb), capture_output=True,
                              text=True, check=True, env=dict(os.environ, PYTHONPATH=str(REPO)))
        imports.append(float(proc.stdout.strip()))
    frames = sum("image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", []))
    return {"reference_exec_s": statistics.median(runs), "import_s": statistics.median(imports), "frames": frames,
            "reference_exec_s_spread": spread(runs), "import_s_spread": spread(imports)}


# -- main ------------------------------------------------------------------------------------


def table(results: dict) -> str:
    """The headline numbers, one per line."""
    lines = []
    for section, values in results.items():
        if not isinstance(values, dict):
            continue
        for key, value in values.items():
            if isinstance(value, dict) or key.endswith("_spread"):
                continue
            shown = f"{value:.3g}" if isinstance(value, float) else str(value)
            spread_of = values.get(key + "_spread")
            extra = (f"   (min {spread_of['min']:.3g}, max {spread_of['max']:.3g}, n={spread_of['n']})"
                     if isinstance(spread_of, dict) else "")
            lines.append(f"{section + '.' + key:<45} {shown:>10}{extra}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, required=True, help="where the JSON goes")
    parser.add_argument("--quick", action="store_true", help="a small run that only shows the benchmark works")
    parser.add_argument("--repeat", type=int, default=None, help="repetitions of each timing (default 3, quick 1)")
    parser.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated sections of {SECTIONS}")
    args = parser.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 3)
    chosen = [s for s in args.only.split(",") if s]
    unknown = set(chosen) - set(SECTIONS)
    if unknown:
        parser.error(f"unknown section(s) {sorted(unknown)}; choose from {', '.join(SECTIONS)}")
    runners = {
        "pick": lambda: bench_pick(repeat),
        "render": lambda: bench_render(repeat, 5 if args.quick else 30),
        "grading": lambda: bench_grading(repeat, 1 if args.quick else 10, "lab07_01", dask=True),
        "grading_extensions": lambda: bench_grading(repeat, 1 if args.quick else 10, "lab07_01_extensions"),
        "sweep": lambda: bench_sweep(repeat, 8 if args.quick else 1000),
        "notebook": lambda: bench_notebook(repeat),
    }
    results: dict = {"quick": args.quick, "repeat": repeat, "cpus": os.cpu_count(), "mujoco": mujoco.__version__}
    for section in SECTIONS:
        if section in chosen:
            print(f"benchmarking {section} ...", file=sys.stderr, flush=True)
            start = time.perf_counter()
            results[section] = runners[section]()
            results[section]["section_s"] = time.perf_counter() - start
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    print(table(results))
    print(f"\nwritten to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
