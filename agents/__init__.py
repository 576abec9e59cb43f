"""Training, evaluation and baselines for cablegym (run as ``python -m agents.<prog>``)."""
