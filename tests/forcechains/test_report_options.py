"""The report draws the analysis it reports: the maps use the options the analysis documents record (issue 19).

Run folders are built without an engine (`tests.support.builders.build_run`), analysed
with `analysis.runs.runner.analyze_run` and reported in this process, the map
functions of `forcechains.figures.paper` wrapped to catch the `ForceChains` they draw.
"""

import json
from dataclasses import replace

import pytest

import forcechains.figures.paper as paper_figures
from analysis.finder import find_force_chains
from analysis.runs.folder import analysis_path, read_analysis, read_run_analyses, read_snapshot_file, snapshot_path
from analysis.runs.runner import AnalysisOptions, analyze_run
from forcechains.cli import main
from tests.support.builders import build_run

DEPTHS = (0.0, 0.01, 0.02)
"""The depths of `build_run`; the maps are those of the deepest."""
MAPS = ("sigma3_field", "sigma3_directions", "chain_particles")
"""The figures of `forcechains.figures.paper` drawn from a `ForceChains`."""
OPTIONS = {
    "alpha 30": AnalysisOptions(alpha=30.0),
    "branching all": AnalysisOptions(branching="all"),
    "no mean filter": AnalysisOptions(mean_filter=False),
    "readings": AnalysisOptions(step3="literal", start="random", start_seed=3, strong_bands=2),
    "region following the punch": AnalysisOptions(region=((2.0, 2.0), (16.0, 16.0)), follow_punch=True),
}
HEADER = {
    "alpha 30": "; alpha = 30 deg.",
    "branching all": "; alpha = 45 deg, analysed with `--branching all`.",
    "no mean filter": "; alpha = 45 deg, analysed with `--no-mean-filter`.",
    "readings": "; alpha = 45 deg, analysed with `--step3 literal --start-order random --start-seed 3 --strong-bands 2`.",
    "region following the punch": "; alpha = 45 deg, analysed with `--region 2,16,2,16 --follow-punch`.",
}


@pytest.fixture
def drawn(monkeypatch) -> list:
    """The `ForceChains` of every map the report draws, in drawing order."""
    results = []
    for name in MAPS:
        def capture(path, snapshot, result, *args, _draw=getattr(paper_figures, name), **kwargs):
            results.append(result)
            return _draw(path, snapshot, result, *args, **kwargs)

        monkeypatch.setattr(paper_figures, name, capture)
    return results


def report(*args: str) -> int:
    """``forcechains report ...`` in this process; its exit status."""
    return main(["report", *args])


@pytest.mark.parametrize("case", OPTIONS)
def test_the_maps_are_drawn_with_the_options_of_the_analysis(case, tmp_path, drawn):
    options = OPTIONS[case]
    run = build_run(tmp_path / "run")
    analyze_run(run, options)
    document = read_run_analyses(run)[-1]
    assert document["depth"] == DEPTHS[-1]
    assert report(str(run)) == 0
    assert len(drawn) == 4  # sigma3, directions, two chain maps
    for result in drawn:
        assert [chain.tolist() for chain in result.chains] == document["chains"]
        assert json.loads(json.dumps(result.stats)) == document["stats"]  # the region's particles, shifted
        assert (result.alpha, result.branching, result.mean_filter) == (options.alpha, options.branching,
                                                                          options.mean_filter)
        assert (result.step3, result.start, result.strong_bands) == (options.step3, options.start,
                                                                     options.strong_bands)
    _, snapshot = read_snapshot_file(snapshot_path(run, DEPTHS[-1]))
    unshifted = replace(options, follow_punch=False).analyze(snapshot, 1.0)
    default = find_force_chains(snapshot, thickness=1.0)
    assert json.loads(json.dumps(unshifted.stats if options.follow_punch else default.stats)) != document["stats"]
    assert HEADER[case] in (run / "report" / "report.md").read_text().split("\n")[2]
    assert AnalysisOptions.from_document(document) == options


def test_a_default_analysis_document_is_unchanged(tmp_path):
    run = build_run(tmp_path / "run")
    analyze_run(run)
    for depth in DEPTHS:
        _, snapshot = read_snapshot_file(snapshot_path(run, depth))
        result = find_force_chains(snapshot, thickness=1.0)
        expected = json.dumps({
            "depth": depth, "alpha": 45.0, "stats": result.stats, "chains": [c.tolist() for c in result.chains],
            "particles": {"id": result.ids.tolist(), "sigma3": result.sigma3.tolist(),
                          "high_stress": result.high_stress.tolist(), "chain": result.chain_id.tolist()}})
        assert analysis_path(run, depth).read_text() == expected
        assert AnalysisOptions.from_document(read_analysis(analysis_path(run, depth))) == AnalysisOptions()


def test_documents_record_branching_and_the_mean_filter_only_when_not_the_default(tmp_path):
    run = build_run(tmp_path / "run", depths=(0.0,))
    for options, keys in (
        (AnalysisOptions(branching="all"), {"branching": "all"}),
        (AnalysisOptions(mean_filter=False), {"mean_filter": False}),
        (AnalysisOptions(branching="all", mean_filter=False, strong_bands=2),
         {"strong_bands": 2, "branching": "all", "mean_filter": False}),
    ):
        analyze_run(run, options)
        document = read_analysis(analysis_path(run, 0.0))
        assert list(document) == ["depth", "alpha", *keys, "stats", "chains", "particles"]
        assert {key: document[key] for key in keys} == keys
        assert AnalysisOptions.from_document(document) == options


def test_another_alpha_than_the_analysis_is_refused_with_the_command_to_reanalyse(tmp_path, capsys):
    run = build_run(tmp_path / "run")
    analyze_run(run, AnalysisOptions(alpha=30.0, branching="all"))
    capsys.readouterr()  # the analyses' progress bars
    assert report(str(run), "--alpha", "45") == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "alpha = 30 deg" in line and f"`forcechains analyze {run} --alpha 45 --branching all`" in line
    assert not (run / "report").exists()
    assert report(str(run), "--alpha", "30") == 0


def test_runs_analysed_with_different_options_are_refused(tmp_path, capsys):
    runs = [build_run(tmp_path / f"seed{k}", seed=10 * k) for k in range(2)]
    analyze_run(runs[0], AnalysisOptions(alpha=30.0))
    analyze_run(runs[1])
    capsys.readouterr()  # the analyses' progress bars
    assert report(*map(str, runs), "--out", str(tmp_path / "seeds")) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "different options" in line and f"{runs[0]} with --alpha 30" in line and f"{runs[1]} with --alpha 45" in line


def test_an_analysis_whose_chains_the_snapshot_no_longer_gives_is_refused(tmp_path, capsys):
    run = build_run(tmp_path / "run")
    analyze_run(run, AnalysisOptions(alpha=30.0))
    path = analysis_path(run, DEPTHS[-1])
    document = read_analysis(path)
    document["chains"] = document["chains"][1:]
    path.write_text(json.dumps(document))
    capsys.readouterr()  # the analyses' progress bars
    assert report(str(run)) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert str(path) in line and "changed since" in line and f"forcechains analyze {run} --alpha 30" in line
