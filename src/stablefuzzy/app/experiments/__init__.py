"""stablefuzzy.app.experiments."""
