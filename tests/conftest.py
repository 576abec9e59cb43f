"""Shared test setup: tests/ on sys.path (for ``reference_model``) and a headless matplotlib."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before any test imports pyplot: rendering must work without a display

TESTS_DIR = str(Path(__file__).resolve().parent)
if TESTS_DIR not in sys.path:
    sys.path.insert(0, TESTS_DIR)
