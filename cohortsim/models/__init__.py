"""Physical models: one per file (compute, battery, thermal, radio, mobility, workload, faults)."""
