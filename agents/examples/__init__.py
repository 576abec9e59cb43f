"""Examples of training on cablegym with other libraries (``python -m agents.examples.NAME``)."""
