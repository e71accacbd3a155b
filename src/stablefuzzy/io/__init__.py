"""stablefuzzy.io."""
