"""The Textual app (the only package that imports Textual): ``make_app`` in :mod:`bgtui.tui.app`."""
