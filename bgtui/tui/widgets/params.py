"""The planner's settings: one compact row per option, checked as you type.

An empty field means "the algorithm's default", shown as the placeholder, so switching the
algorithm changes every untouched field with it. Each field is checked on its own with
:meth:`PlanConfig.for_algorithm` (the rules live in the engine, not here) and the engine's
message -- ``--population must be an integer in 2..100000, got 1`` -- is shown under the field.

Lengths and curvatures are in the map's unit, named beside the field. What belongs to one map --
the population, generations, samples and control points chosen for its size, a clearance or a
curvature limit in its units -- is not carried over to a map of another size: those fields go
back to their defaults (:meth:`ParamsPanel.reset_map_settings`) and the app says which. The
headings are the query's, like the start and goal: a map brings its own (the app sets them).

The focused field is marked (its label in the accent colour, bold, and its box tinted), and
escape or enter goes back to the map; the footer says so while a field has the focus.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, VerticalScroll
from textual.message import Message
from textual.widgets import Input, Label, Select, Static

from bgtui.core import algorithms
from bgtui.core.model.config import ALGORITHMS, CURVES, DEFAULT_ALGORITHM, ConfigError, PlanConfig
from bgtui.core.model.problem import heading_radians
from bgtui.io.values import FLOAT, WHOLE
from bgtui.io.values import quoted
from bgtui.printable import printable
from bgtui.tui.widgets.safe_input import SafeInput


@dataclass(frozen=True)
class Field:
    name: str  # PlanConfig attribute, or for "deg" the Problem's (a heading)
    label: str
    kind: str  # "int", "float", "float?" (empty = none), "choice", "deg" (empty = none)
    choices: tuple[str, ...] = ()

    @property
    def option(self) -> str:
        return "--" + self.name.replace("_", "-")


FIELDS: tuple[Field, ...] = (
    Field("algorithm", "algorithm", "choice", ALGORITHMS),
    Field("population", "population", "int"),
    Field("generations", "generations", "int"),
    Field("stall_generations", "stall gens", "int"),
    Field("crossover", "crossover", "float"),
    Field("mutation", "mutation", "float"),
    Field("penalty", "penalty", "float"),
    Field("control_points", "control pts", "int"),
    Field("curve", "curve", "choice", CURVES),
    Field("samples", "samples", "int"),
    Field("seed", "seed", "int"),
    Field("max_curvature", "max curv.", "float?"),
    Field("clearance", "clearance", "float"),
    Field("start_heading", "start hdg °", "deg"),
    Field("goal_heading", "goal hdg °", "deg"),
)
#: the query's fields (degrees, map frame), not the planner's settings
HEADINGS = ("start_heading", "goal_heading")
_BY_NAME = {f.name: f for f in FIELDS}
# what a map's size or units decide (see the module docstring)
MAP_SETTINGS = ("population", "generations", "samples", "control_points", "clearance",
                "max_curvature")


def label_of(f: Field, length_unit: str) -> str:
    """The field's label, with the map's unit where the value has one."""
    if f.name == "clearance":
        return f"clearance {length_unit}"
    if f.name == "max_curvature":
        return f"max curv 1/{length_unit}"
    return f.label


def parse(field: Field, text: str) -> Any:
    """The value typed in ``field`` (None for empty = default); ConfigError if it is not one."""
    text = text.strip()
    if not text:
        return None
    # ASCII digits only, as on the command line and in the New-map dialog: int() and float()
    # also take "1_000" and Arabic-Indic digits ("\u0663" was a population of 3)
    if field.kind == "int":
        if not WHOLE.fullmatch(text):
            raise ConfigError(f"{field.option} must be an integer, got {quoted(text)}")
        return int(text)
    if field.kind in ("float", "float?", "deg"):
        if field.kind == "float?" and text.lower() in ("none", "-", "off"):
            return "none"                  # lifts the limit (empty keeps the default)
        if field.kind == "float?" and text.lower() == "cell":
            return "cell"
        value = float(text) if FLOAT.fullmatch(text) else math.nan
        if not math.isfinite(value):
            raise ConfigError(f"{field.option} must be a number, got {quoted(text)}")
        return value
    return text


class ParamsPanel(VerticalScroll, can_focus=False):
    """Inputs for every planner setting, with the error beside each field."""

    BINDINGS = [
        Binding("escape", "leave", "Map"),
        Binding("tab", "app.focus_next", "Next"),
    ]

    DEFAULT_CSS = """
    ParamsPanel {
        height: auto;
        max-height: 100%;
        padding: 0 1;
        & .param-row { height: 1; }
        & .param-label { width: 13; color: $text-muted; }
        & .param-row.-focused > .param-label { color: $text-accent; text-style: bold; }
        & Input { width: 1fr; max-width: 20; }
        & Input:focus { background: $accent 30%; }
        & Select { width: 1fr; max-width: 20; }
        & Select:focus > SelectCurrent { background: $accent 30%; }
        & .param-error { color: $text-error; height: auto; padding-left: 13; display: none; }
        & .param-error.-shown { display: block; }
        & Input.-invalid { color: $text-error; text-style: bold underline; }
    }
    """

    def __init__(self, *, id: str | None = None, cursor_blink: bool = True,
                 length_unit: str = "u") -> None:
        super().__init__(id=id)
        self._cursor_blink = cursor_blink
        self._unit = length_unit
        self.errors: dict[str, str] = {}

    def compose(self) -> ComposeResult:
        defaults = PlanConfig.for_algorithm(DEFAULT_ALGORITHM)
        for f in FIELDS:
            with Horizontal(classes="param-row"):
                yield Label(label_of(f, self._unit), classes="param-label",
                            id=f"label-{f.name}")
                if f.kind == "choice":
                    yield Select([(c, c) for c in f.choices], value=_default(defaults, f.name),
                                 allow_blank=False, compact=True, id=f"param-{f.name}")
                else:
                    inp = SafeInput(placeholder=_shown(_default(defaults, f.name)), compact=True,
                                id=f"param-{f.name}", select_on_focus=False)
                    inp.cursor_blink = self._cursor_blink
                    yield inp
            # (an error quotes what was typed: as markup, "[/]" crashed the app)
            yield Static("", classes="param-error", id=f"error-{f.name}", markup=False)

    def on_descendant_focus(self, event) -> None:
        row = event.widget.parent
        if row is not None and row.has_class("param-row"):
            row.add_class("-focused")

    def on_descendant_blur(self, event) -> None:
        row = event.widget.parent
        if row is not None and row.has_class("param-row"):
            row.remove_class("-focused")

    def action_leave(self) -> None:
        self.screen.set_focus(self.screen.grid_view)    # now: the keys behind it follow

    def set_units(self, length_unit: str) -> None:
        if length_unit != self._unit:
            self._unit = length_unit
            for f in FIELDS:
                self.query_one(f"#label-{f.name}", Label).update(label_of(f, length_unit))

    def reset_map_settings(self) -> list[str]:
        """Empty the fields that belong to the last map (:data:`MAP_SETTINGS`); returns
        ``population (was 200)`` for each one that had a value."""
        reset = []
        for name in MAP_SETTINGS:
            widget = self.query_one(f"#param-{name}", Input)
            if widget.value.strip():
                reset.append(f"{_BY_NAME[name].label} (was {widget.value.strip()})")
                widget.value = ""
                self.check(name)
        return reset

    def first_field(self):
        return self.query_one(f"#param-{FIELDS[0].name}")

    # -- values ---------------------------------------------------------------------------------
    @property
    def algorithm(self) -> str:
        value = self.query_one("#param-algorithm", Select).value
        return value if isinstance(value, str) else DEFAULT_ALGORITHM

    def raw(self, name: str) -> Any:
        """The value of one field as typed (None when empty)."""
        widget = self.query_one(f"#param-{name}")
        if isinstance(widget, Select):
            return widget.value if isinstance(widget.value, str) else None
        return parse(_BY_NAME[name], widget.value)

    def set_value(self, name: str, value: Any) -> None:
        widget = self.query_one(f"#param-{name}")
        if isinstance(widget, Select):
            widget.value = value
        else:
            widget.value = "" if value is None else str(value)
        self.check(name)

    def config(self) -> PlanConfig:
        """The settings as a PlanConfig; ConfigError (also shown by its field) if any is bad."""
        self.check_all()
        if self.errors:
            name = next(f.name for f in FIELDS if f.name in self.errors)
            raise ConfigError(self.errors[name])
        overrides = {f.name: self.raw(f.name) for f in FIELDS
                     if f.name != "algorithm" and f.name not in HEADINGS}
        return PlanConfig.for_algorithm(self.algorithm, **overrides)

    def headings(self) -> tuple[float | None, float | None]:
        """The start and goal headings, radians in the map frame (None where empty); as
        :meth:`config`, ConfigError if a field is bad."""
        self.check_all()
        for name in HEADINGS:
            if name in self.errors:
                raise ConfigError(self.errors[name])
        return self.typed_headings()

    def unreadable_headings(self) -> str:
        """The error of a heading field that is not a number, which the query cannot take (so a
        save would write the last heading that was one), or ''."""
        for name in HEADINGS:
            try:
                self.raw(name)
            except ConfigError as exc:
                return str(exc)
        return ""

    # -- checking -------------------------------------------------------------------------------
    def check(self, name: str) -> str:
        """Check one field; show and return its error ('' if fine)."""
        f = _BY_NAME[name]
        error = ""
        try:
            value = self.raw(name)
            if name in HEADINGS:        # the engine's rule: which planners keep a heading
                algorithms.check_headings(self.algorithm, *(
                    value if n == name else None for n in HEADINGS))
            elif name != "algorithm":
                PlanConfig.for_algorithm(self.algorithm, **{name: value})
        except ConfigError as exc:
            error = str(exc)
        if error:
            self.errors[name] = error
        else:
            self.errors.pop(name, None)
        label = self.query_one(f"#error-{name}", Static)
        label.update(printable(error))
        label.set_class(bool(error), "-shown")
        if f.kind != "choice":
            self.query_one(f"#param-{name}", Input).set_class(bool(error), "-invalid")
        return error

    def check_all(self) -> None:
        for f in FIELDS:
            self.check(f.name)

    class HeadingsChanged(Message):
        """A heading field was edited: the start's and the goal's heading as typed (radians,
        None where empty or not a number), for the map to draw."""

        def __init__(self, start: float | None, goal: float | None) -> None:
            super().__init__()
            self.start, self.goal = start, goal

    def typed_headings(self) -> tuple[float | None, float | None]:
        """The headings as typed (radians; None where empty or not a number), whatever the
        algorithm makes of them."""
        def one(name: str) -> float | None:
            try:
                value = self.raw(name)
            except ConfigError:
                return None
            return None if value is None else heading_radians(value)
        return one(HEADINGS[0]), one(HEADINGS[1])

    def on_input_changed(self, event: Input.Changed) -> None:
        if event.input.id and event.input.id.startswith("param-"):
            name = event.input.id.removeprefix("param-")
            self.check(name)
            if name in HEADINGS:
                self.post_message(self.HeadingsChanged(*self.typed_headings()))

    def on_select_changed(self, event: Select.Changed) -> None:
        if event.select.id == "param-algorithm":
            defaults = PlanConfig.for_algorithm(self.algorithm)
            for f in FIELDS:
                if f.name == "algorithm":
                    continue
                widget = self.query_one(f"#param-{f.name}")
                if isinstance(widget, Select):
                    widget.value = _default(defaults, f.name)  # e.g. the algorithm's curve
                else:
                    widget.placeholder = _shown(_default(defaults, f.name))
            self.check_all()
        elif event.select.id and event.select.id.startswith("param-"):
            self.check(event.select.id.removeprefix("param-"))


def _default(config: PlanConfig, name: str) -> Any:
    """A field's default: the algorithm's setting, or no heading."""
    return None if name in HEADINGS else getattr(config, name)


def _shown(value: Any) -> str:
    return "none" if value is None else str(value)
