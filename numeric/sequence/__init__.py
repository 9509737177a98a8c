"""The sequence solver of the time-discrete flexions (3.5), in stages.

numeric.flexion's public functions (extrapolate 3.5.1, handle_flexion 3.5.2,
interpolate 3.5.3) and numeric.refine (4.2) call :func:`numeric.flexion.solve_sequence`,
which only sequences these stages, each in one module:

1. :mod:`.inputs` -- input and scaling: positions in units of the mean edge
   length of M_0, the handle, given derivatives (:class:`SequenceInput`);
2. :mod:`.start` -- the start: initial derivatives (3.1, or the given ones,
   (17)-normalised);
3. :mod:`.build` -- problem building: energies (21) from residual blocks
   (numeric.energies, numeric.residuals), the LM goal and the admissible set;
4. :mod:`.solve` -- the solve: the staged LM strategy (numeric.lm with
   numeric.sparse's solvers);
5. numeric.polish -- the polish to machine precision (its own stage);
6. :mod:`.result` -- the result record: metrics (Table 1), success.

Options of the whole driver: :class:`numeric.sequence.options.SequenceOptions`
(one frozen record, as Ceres' ``Solver::Options``).
"""
