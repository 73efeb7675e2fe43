"""The shared core of grading: declarations, registry, secret and seeds, evidence, replay, verdicts, mutants.

Nothing here names an assignment.
"""
