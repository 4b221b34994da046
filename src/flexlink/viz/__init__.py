"""Pictures of results: time-series plots, mechanism snapshots, animations (matplotlib Agg)."""
