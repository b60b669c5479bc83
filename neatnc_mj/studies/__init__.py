"""What is measured with trained controllers: evaluation, sweeps, robustness, reports,
statistics."""
