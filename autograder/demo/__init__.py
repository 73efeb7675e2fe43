"""The bundled demo class: five realistic submissions of Lab 07-01 (see ``autograder.mutants``)."""

from pathlib import Path

SUBMISSIONS = Path(__file__).resolve().parent / "submissions"
