"""Widgets of the bgtui app."""
