"""Exit codes of ``qmm`` (DESIGN.md section 7)."""

EXIT_OK = 0               # the work ran (certify, flex, refine, demo: whatever the verdict; files written)
EXIT_SOLVER_FAILED = 1    # a solver did not reach its goal: nothing written
EXIT_BAD_INPUT = 2        # bad input: one line "qmm: error: ...", nothing written
