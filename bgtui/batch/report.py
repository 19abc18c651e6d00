"""What a batch reports: the JSON line per run, the --runs statistics, and the human summary.

Every figure comes from the export document itself (``bgtui.path/1``, parsed back), for a run
planned now and for one a ``--resume`` found already done alike, so the two report the same
line. The human summary goes to stderr: one line per plan for a single query, and for a suite
a table at the end (per map and overall); file names and labels are printed literally (rich
Text, never markup).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from bgtui.printable import printable

__all__ = ["Figures", "PlanLines", "SuiteTable", "failure_reason", "run_record",
           "run_statistics"]


def run_record(doc: dict[str, Any]) -> dict[str, Any]:
    """The JSON line's figures of one run, from its export document."""
    planner = doc["planner"]
    return {"start": doc["start"]["cell"], "goal": doc["goal"]["cell"],
            "algorithm": planner["algorithm"], "seed": planner["seed"],
            "feasible": doc["feasible"], "length": doc["length"],
            "lower_bound": doc["lower_bound"], "gap": doc["gap"],
            "max_curvature": doc["max_curvature"],
            "generation_found": planner["generation_found"],
            "time": planner["timings"].get("total", 0.0)}


def failure_reason(doc: dict[str, Any]) -> str:
    """Why a plan is not feasible: the collision certifier's reason, the curvature, or both.

    The curvature limit is the export's own, the one the verdict applied: with a clearance
    and no limit set it is 1 / clearance, which the settings alone do not give."""
    reasons = []
    if not doc["collision_free"]:
        reasons.append(doc["certificate"])
    if not doc["curvature_ok"]:
        limit, source = doc.get("curvature_limit"), doc.get("curvature_limit_source")
        over = f"the limit {limit:g}" if isinstance(limit, (int, float)) else "its limit"
        reasons.append(f"max |curvature| {_num(doc['max_curvature'], 4)} is over {over}"
                       + (f" ({source})" if source else ""))
    return "; ".join(reasons) or "not certified"


def _num(v: float | None, places: int) -> str:
    return "inf" if v is None else f"{v:.{places}f}"


@dataclass(frozen=True)
class Figures:
    """What the summaries need of one run (an export holds its whole history and samples)."""

    length: float
    feasible: bool
    generation: int
    time: float
    gap: float
    lower_bound: float

    @classmethod
    def of(cls, record: dict[str, Any]) -> "Figures":
        nan = math.nan
        return cls(record["length"], record["feasible"], record["generation_found"],
                   record["time"], nan if record["gap"] is None else record["gap"],
                   nan if record["lower_bound"] is None else record["lower_bound"])


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def run_statistics(runs: list[Figures]) -> dict[str, Any]:
    """Best, median, mean and standard deviation of length over runs, as GA papers report."""
    import statistics  # with fractions, decimal and random: only --runs > 1 needs them

    lengths = [r.length for r in runs]
    feas = [r.length for r in runs if r.feasible]
    out: dict[str, Any] = {
        "runs": len(runs),
        "feasible_rate": len(feas) / len(runs),
        "length_best": min(lengths), "length_median": statistics.median(lengths),
        "length_mean": statistics.fmean(lengths),
        "length_std": statistics.stdev(lengths) if len(lengths) > 1 else 0.0,
        "feasible_length_best": min(feas) if feas else None,
        "feasible_length_median": statistics.median(feas) if feas else None,
        "generations_median": statistics.median(r.generation for r in runs),
        "time_median": statistics.median(r.time for r in runs),
        "lower_bound": _finite(runs[0].lower_bound),
    }
    # the gap of the feasible plans, as the suite's table and `bgtui reproduce` give it: a curve
    # through a wall is shorter than the bound (a median of -32 % with none feasible)
    gaps = [r.gap for r in runs if r.feasible and math.isfinite(r.gap)]
    out["gap_median"] = statistics.median(gaps) if gaps else None
    return out


class PlanLines:
    """One stderr line per plan of a single query (and per --runs summary); silent without a
    console (--quiet). A suite prints its table instead (:class:`SuiteTable`)."""

    def __init__(self, console) -> None:
        self.console = console

    def _print(self, *parts: str | tuple[str, str]) -> None:
        from rich.text import Text

        assert self.console is not None
        shown = [printable(p) if isinstance(p, str) else (printable(p[0]), p[1]) for p in parts]
        self.console.print(Text.assemble(*shown), soft_wrap=True)

    def run(self, doc: dict[str, Any], target: str) -> None:
        if self.console is None:
            return
        if doc["feasible"]:
            verdict: tuple[str, str] = ("feasible", "green")
            why = doc["certificate"]
        else:
            verdict, why = ("NOT feasible", "red"), failure_reason(doc)
        # (a ROS map's lengths are metres: said, as the app says them; map units are nameless)
        m = " m" if doc["map"].get("units") == "m" else ""
        per = " 1/m" if m else ""
        gap = ""
        if doc["gap"] is not None:
            gap = f", gap {doc['gap'] * 100:.2f}% over {doc['lower_bound']:.2f}{m}"
            if doc["gap"] < 0:   # (as the app says it: not a better path, one through walls)
                gap += " (below the shortest clear path: this one is not clear)"
        planner = doc["planner"]
        self._print(
            f"{doc['start']['cell']} -> {doc['goal']['cell']} "
            f"[{planner['algorithm']}, seed {planner['seed']}]: ", verdict,
            f" ({why}); length {doc['length']:.4f}{m}{gap}; max |curvature| "
            f"{_num(doc['max_curvature'], 4)}{per}; best at generation "
            f"{planner['generation_found']}; {planner['timings'].get('total', 0.0) * 1000:.0f} "
            f"ms -> ", target)

    def stats(self, start: int, goal: int, s: dict[str, Any]) -> None:
        if self.console is None:
            return
        self._print(
            f"{start} -> {goal} over {s['runs']} runs: "
            f"feasible {s['feasible_rate'] * 100:.0f}%, length best {s['length_best']:.4f} "
            f"median {s['length_median']:.4f} mean {s['length_mean']:.4f} "
            f"sd {s['length_std']:.4f}")


@dataclass
class _Tally:
    runs: int = 0
    impossible: int = 0
    feasible: int = 0
    resumed: int = 0
    gaps: list[float] = field(default_factory=list)  # of certified-feasible plans
    times: list[float] = field(default_factory=list)

    def add(self, record: dict[str, Any] | None, resumed: bool) -> None:
        self.runs += 1
        self.resumed += resumed
        if record is None:
            self.impossible += 1
            return
        self.times.append(record["time"])
        if record["feasible"]:
            self.feasible += 1
            if record["gap"] is not None:
                self.gaps.append(record["gap"])

    def cells(self) -> list[str]:
        import statistics

        planned = self.runs - self.impossible
        rate = f"{self.feasible / planned:.1%}" if planned else "-"
        return [str(self.runs), str(self.impossible), rate, _pct(_quantile(self.gaps, 0.5)),
                _pct(_quantile(self.gaps, 0.95)),
                "-" if not self.times else f"{statistics.median(self.times) * 1000:.0f} ms"]


def _quantile(values: list[float], q: float) -> float | None:
    """The q-quantile, linear between order statistics (numpy's default); None if empty."""
    if not values:
        return None
    s = sorted(values)
    pos = q * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v:.2%}"


class SuiteTable:
    """Per map and overall: runs, impossible queries, feasible rate (of the runs planned),
    median and 95th-percentile gap (of the certified-feasible plans) and median plan time."""

    HEADERS = ("map", "runs", "impossible", "feasible", "gap median", "gap p95", "time median")

    def __init__(self) -> None:
        self.maps: dict[str, _Tally] = {}
        self.total = _Tally()

    def add(self, map_name: str, record: dict[str, Any] | None, resumed: bool = False) -> None:
        """A run's record, or None for an impossible query."""
        self.maps.setdefault(map_name, _Tally()).add(record, resumed)
        self.total.add(record, resumed)

    @property
    def done(self) -> int:
        return self.total.runs

    def rows(self) -> list[list[str]]:
        rows = [[printable(name), *tally.cells()] for name, tally in self.maps.items()]
        return rows + [["all", *self.total.cells()]]

    def print(self, console, title: str) -> None:
        from rich import box
        from rich.table import Table
        from rich.text import Text

        rows = self.rows()
        widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(self.HEADERS)]
        table = Table(title=title, box=box.SIMPLE_HEAD, title_justify="left", safe_box=True)
        for header, width in zip(self.HEADERS, widths):
            table.add_column(header, no_wrap=True, min_width=width)
        for i, row in enumerate(rows):
            table.add_row(*map(Text, row), end_section=i == len(self.maps) - 1)
        # as wide as it needs (a log file's console is 80 columns): names are never cut
        console.print(table, width=max(console.width, sum(widths) + 3 * len(widths) + 2),
                      crop=False)
