"""stablefuzzy.experiments."""
