"""The grading engine: intake, assembly, sandbox, runner, batch, gradebook, feedback, reports, Code Quality,
and the nbgrader preprocessor. It never names an assignment; it reads each one's declaration.
"""
