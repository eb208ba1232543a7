"""`forcechains report` on built run folders: every figure, numbers equal to the analysis JSON."""

import json
import subprocess
import sys

import numpy as np

from tests.support.builders import build_run

FIGURES = ("contacts-under-punch", "contacts-bed", "sigma3", "directions", "chains-under-punch", "chains-bed",
           "evolution", "lengths", "punch-force")


def forcechains(*args):
    return subprocess.run([sys.executable, "-m", "forcechains", *args], capture_output=True, text=True)


def test_report_has_every_figure_and_the_analysis_numbers(tmp_path):
    run = build_run(tmp_path / "run")
    assert forcechains("analyze", str(run)).returncode == 0
    done = forcechains("report", str(run))
    assert done.returncode == 0, done.stderr
    out = run / "report"
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 5000, name
    text = (out / "report.md").read_text()
    for depth in (0.0, 0.01, 0.02):
        stats = json.loads((run / "analysis" / f"depth-{depth:.4f}.json").read_text())["stats"]
        row = next(line for line in text.splitlines() if line.startswith(f"| {100 * depth:.1f} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == f"{stats['n_particles']}"
        assert cells[2] == f"{stats['fraction_high_stress']:.1%}" and cells[3] == f"{stats['fraction_in_chains']:.1%}"
        assert cells[5] == f"{stats['n_chains']}" and cells[6] == f"{stats['mean_length']:.2f}"  # a count is whole
        assert cells[8] == f"{np.interp(depth, np.arange(30) * 0.001, 2.0 * np.arange(30)):.3g}"
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGURES)
    assert "Table I is inconsistent" in text and "numpy" in text


def test_report_says_which_snapshot_is_missing_and_renders_the_rest(tmp_path):
    run = build_run(tmp_path / "run", depths=(0.0, 0.02))
    forcechains("analyze", str(run))
    done = forcechains("report", str(run))
    assert done.returncode == 0, done.stderr
    text = (run / "report" / "report.md").read_text()
    assert "no snapshot (or no analysis) at depth 1%" in text
    assert "| 2.0 |" in text and (run / "report" / "evolution.png").exists()


def test_report_of_seeds_gives_mean_and_spread(tmp_path):
    runs = [build_run(tmp_path / f"seed{k}", seed=10 * k) for k in range(3)]
    for run in runs:
        forcechains("analyze", str(run))
    done = forcechains("report", *map(str, runs), "--out", str(tmp_path / "seeds"))
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "seeds" / "report.md").read_text()
    assert "3 seeds: mean +- standard deviation" in text and " +- " in text.split("| 0.0 |")[1].splitlines()[0]


def test_report_before_analysis_is_a_clear_error(tmp_path):
    run = build_run(tmp_path / "run")
    done = forcechains("report", str(run))
    assert done.returncode == 2 and "run `forcechains analyze" in done.stderr


def test_table_cells_show_counts_whole_and_no_negative_zero():
    from forcechains.report import _mean_cell

    assert _mean_cell("punch_force", "{:.3g}", [-0.0]) == "0"
    assert _mean_cell("n_chains", "{:.0f}", [206]) == "206"
    assert _mean_cell("n_chains", "{:.0f}", [206, 209]) == "207.5 +- 2.1"
    assert _mean_cell("mean_length", "{:.2f}", [None]) == "-"
