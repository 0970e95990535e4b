"""Simulation: scenarios and data plans, guidance and autopilots, the batch RK4 runner (vessels -> DataFrame).

Imports only ``oddit.vessels`` (and ``oddit.errors``); it knows no twin.
"""
