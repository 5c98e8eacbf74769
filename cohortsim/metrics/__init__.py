"""Streaming metrics (counters and fixed-size sketches) and the run summary."""
