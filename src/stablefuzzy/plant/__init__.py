"""stablefuzzy.plant."""
