"""Results: solutions with outputs by name."""
