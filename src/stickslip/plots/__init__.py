"""Figures drawn from result Datasets (:mod:`.figures`) and from a sweep's dataset (:mod:`.sweep`).

Plots never run a simulation.
"""
