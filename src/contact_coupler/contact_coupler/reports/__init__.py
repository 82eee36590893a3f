"""Generated reports of the simulator: ``bench`` writes BENCHMARKS.md (``railcat bench``) and
``validation`` writes VALIDATION.md (``railcat validate``). Every number in a report is measured
by the invocation that writes it; the files are outputs, not documents to edit.
"""

# The code before the compiled time step (issue: real time on one core): BENCHMARKS.md sets its
# targets against this commit's speed, measured anew by each `railcat bench`, and VALIDATION.md
# checks that its answers are still this commit's.
REFERENCE_COMMIT = "1fc9cff"
