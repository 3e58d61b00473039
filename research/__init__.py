"""Research on the agents: comparisons, result tables and experiment notes (run from a checkout, not installed)."""
