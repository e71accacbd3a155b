"""stablefuzzy.controllers."""
