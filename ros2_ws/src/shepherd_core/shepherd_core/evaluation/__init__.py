"""The product's system-level evaluation: batch evaluator, 1H-1T validation and snapshot selection,
their figures, result comparison and pooling (the studies are in :mod:`shepherd_core.studies`)."""
