"""The course's tests, in folders that mirror the code (core, engine, grasplab, assignments, e2e)."""
