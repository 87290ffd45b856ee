"""System-level evaluation: batch evaluator, 1H-1T validation, studies, stall diagnostic, figures."""
