"""Synthetic products for tests, benchmarks and examples: geometry and hand-made relations."""
