"""Evaluation: detection metrics and statistics, RQ1-RQ4 experiments, the DuckDB store, reports and plots.

Imports ``oddit.sim`` and ``oddit.twin``; it knows no page.
"""
