"""``bgtui reproduce``'s printed tables read whole at 80 columns (issue 8: numbers were cut to
``190.…``)."""

from __future__ import annotations

import io

from rich.console import Console

from bgtui.reproduce import QUERIES, TABLE_I, render


def summary(obj, gen, feas, length, gap):
    return {"median_run_seed": 3, "max_curvature_median": 0.0871, "curvature_below_fig5": 6,
            "certified_below_fig5": min(2, round(10 * feas)), "certified": round(10 * feas),
            "objective_median": obj, "objective_best": obj, "generation_median": gen,
            "feasible_rate": feas, "length_best": length, "length_median": length,
            "gap_median": gap, "gap_max": gap, "max_curvature_max": 0.09, "time_median": 0.05}


def rows():
    out = []
    for i, (s, g) in enumerate(QUERIES):
        out.append({"start": s, "goal": g, "table_i": TABLE_I.get((s, g)),
                    "lower_bound": 190.2912 + i,
                    "paper_polyline": summary(1225.4917, 26, 0.4, 226.0, 0.18),
                    "paper_bezier": summary(221.0031 + i, 49, 0.1, 222.0, 0.16),
                    "bgtui": summary(190.9, 5, 1.0, 190.7512 + i, 0.10481),
                    "bgtui_kmax": summary(191.5, 6, 0.9, 191.2804 + i, 0.0087)})
    out[-1]["bgtui_kmax"] = summary(191.5, 6, 0.0, None, None)  # no feasible run
    return out


def printed(width: int = 80) -> str:
    buf = io.StringIO()
    render(rows(), 10, 0.1, console=Console(file=buf, width=width, highlight=False,
                                            color_system=None))
    return buf.getvalue()


def test_every_number_is_whole_at_80_columns():
    text = printed()
    assert "…" not in text
    assert max(len(line.rstrip()) for line in text.splitlines()) <= 80
    for number in ("1225.49", "190.29", "195.29", "190.75", "10.48%", "191.28", "0.87%",
                   "225.50", "221.04", "(26)", "(49)", "40%", "90%", "-13.5%"):
        assert number in text, number


def test_a_query_with_no_feasible_run_shows_a_dash():
    """bgtui's table: a query none of whose runs was feasible has no length, gap or
    comparison, and a feasible share of 0%."""
    ours = printed().split("bgtui: certified length")[1]
    line = next(li for li in ours.splitlines() if li.startswith(" 15 -> 240"))
    assert line.split()[-4:] == ["-", "-", "0%", "-"]


def test_a_median_objective_below_the_shortest_clear_length_is_marked():
    """Printed beside Table I, a median of 208.45 for 0 -> 240 (shortest clear length 224.09)
    read as the paper beaten, where those runs go through walls (a review): it is marked, and
    the caption says what the mark means. Nothing is marked when no median is below."""
    data = rows()
    data[3]["lower_bound"] = 224.09
    data[3]["paper_bezier"] = summary(208.45, 82, 0.1, 230.0, 0.02)
    buf = io.StringIO()
    render(data, 10, 0.1, console=Console(file=buf, width=80, highlight=False,
                                          color_system=None))
    text = buf.getvalue()
    assert "208.45*" in text and text.count("*") == 1 + text.count("* below")
    assert "* below the shortest clear length" in text and "through walls" in text
    assert "*" not in printed().split("bgtui: certified")[0]


def test_fig5_table_gives_the_curvature_counts_and_the_median_runs_seed():
    fig5 = printed().split("Fig. 5 (the paper's GA, Bezier)")[1]
    line = next(li for li in fig5.splitlines() if li.startswith(" 0 -> 255"))
    assert line.split()[3:] == ["0.087", "6/10", "1/1", "3"]
    assert "--seed N --out run.json --svg run.svg" in " ".join(fig5.split())


def test_one_seed_is_not_a_median_and_the_help_has_no_markup(capsys):
    """The titles said "medians of 1 seeds", and --help showed the docstring's ``quotes``."""
    import pytest

    from bgtui.reproduce import main

    buf = io.StringIO()
    render(rows(), 1, 0.1, console=Console(file=buf, width=200, highlight=False,
                                           color_system=None))
    one = " ".join(buf.getvalue().split())
    assert "seed 0;" in one and "seed 0, without" in one and "medians" not in one
    assert "medians over seeds 0-9;" in " ".join(printed(200).split())
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "bgtui reproduce: the paper's Table I" in " ".join(out.split()) and "``" not in out


def test_the_summary_counts_fig5_and_names_the_median_run():
    """_summary's figures from runs in seed order: the lower median by objective (ties to the
    lower seed) is the run Figs. 3-5 are drawn from; the runs below Fig. 5's 0.1, of all and
    of the certified ones."""
    from types import SimpleNamespace

    from bgtui.reproduce import _summary

    def run(objective, kmax, feasible):
        return SimpleNamespace(objective=objective, max_curvature=kmax, feasible=feasible,
                               generation_found=3, length=objective, gap=0.01,
                               timings={"GA": 0.1})

    runs = [run(210.0, 0.05, True), run(200.0, 0.2, False), run(205.0, 0.09, True),
            run(205.0, 0.3, True), run(190.0, 0.08, False)]
    got = _summary(runs)
    # by objective: 190 (4), 200 (1), 205 (2), 205 (3), 210 (0): the third is seed 2
    assert got["median_run_seed"] == 2
    assert (got["curvature_below_fig5"], got["certified_below_fig5"], got["certified"]) == (
        3, 2, 3)
    assert got["max_curvature_median"] == 0.09
    assert _summary(runs[:4])["median_run_seed"] == 2      # lower median of 200, 205, 205, 210

