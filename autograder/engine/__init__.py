"""The grading engine: intake, assembly, sandbox, the record channel, runner, worker, confinement, batch and its
executors, gradebook, course, feedback, stored outputs, reports, Code Quality, LMS files, and the nbgrader
preprocessor. It never names an assignment; it reads each one's declaration.
"""
