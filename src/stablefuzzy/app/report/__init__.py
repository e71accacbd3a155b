"""stablefuzzy.app.report."""
