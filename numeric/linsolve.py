"""The old import path of numeric.sparse.linsolve: a re-export, nothing else.

Kept only because branches written before numeric.sparse existed import
``from .linsolve import NotPositiveDefinite, dense_rows, make_spd_solver``
(numeric/polish.py of engineers "exactflex" and "pipeline").  Import from
:mod:`numeric.sparse` instead; delete this module once nothing imports it.
"""
from .sparse import BlockArrow, NotPositiveDefinite, SPDSolver, available_solvers, dense_rows, make_spd_solver

__all__ = ["NotPositiveDefinite", "SPDSolver", "BlockArrow", "make_spd_solver", "dense_rows",
           "available_solvers"]
