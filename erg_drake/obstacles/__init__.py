"""Obstacles: primitives and closest points (geometry), static sources (sources) and
faulty obstacle sensing made conservative (sensing).
"""
