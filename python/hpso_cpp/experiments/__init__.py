"""Experiments over many plans: the paper's Table 5 (:mod:`.table5`), the sweep over many
generated rule fields (:mod:`.sweep`) and the comparison with OMPL's planners (:mod:`.peers`,
:mod:`.peers_bench`). Each builds plain picklable tasks and runs them on
:func:`hpso_cpp._runner.execute`, so any executor gives the same results."""
