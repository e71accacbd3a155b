"""stablefuzzy.report."""
