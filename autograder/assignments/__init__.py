"""The course's assignments, one package each; see :mod:`autograder.core.registry`."""
