"""Instructor-only grading code of the course: the engine, its shared core, and one package per assignment.

Never released to students.
"""
