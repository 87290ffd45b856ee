"""Studies built on the core (not the product's evaluator): team-size, sensing and robustness sweeps
(:mod:`~shepherd_core.studies.sweeps`), herdability maps and their plots against the SINCRO group's
reference (:mod:`~shepherd_core.studies.herdability`, :mod:`~shepherd_core.studies.herdability_plot`),
the hold study's report, the stall diagnostic and the 1H-1T failure classification."""
