"""Analyses on measured and predicted motions: corridors (functional regression), validation metrics."""
