"""Trained controllers measured: evaluation, sweeps, robustness, videos, reports, statistics."""
