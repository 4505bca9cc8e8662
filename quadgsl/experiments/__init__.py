"""quadgsl.experiments: sweeps and campaigns (parallel executors)."""
