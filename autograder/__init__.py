"""Instructor-only grading code of Lab 07-01: hidden-case seeds, trusted checks, demo class.

Never released to students.
"""
