"""bgtui: smooth path planning with a genetic algorithm over Bezier control points."""

__version__ = "0.1.0"
