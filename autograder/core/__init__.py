"""The shared core of grading: declarations, registry, nbgrader's cell metadata, secret and seeds, evidence,
replay, verdicts, mutants.

Nothing here names an assignment.
"""
