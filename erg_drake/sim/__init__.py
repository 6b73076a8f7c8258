"""Simulation: the scenario's diagram (diagram, names), model-mismatch faults (faults),
Meshcat drawing (visualization) and the headless run with its log (runlog).
"""
