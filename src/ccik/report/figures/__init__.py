"""The report's figures: each function returns a matplotlib Figure (not yet saved)."""
