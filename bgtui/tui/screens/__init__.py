"""Screens of the bgtui app."""
