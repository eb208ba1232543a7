"""The report of analysed run folders (`forcechains report RUN [RUN ...]`): the paper's Section VI.

One run folder gives the figures and a table per depth; several (seeds of
one scene) add mean +- standard deviation of every statistic and error bars
on the evolution figures. Run folders tracked by ``forcechains track`` add
the section "Chains through time" (`forcechains.report_tracks`). Writes ``report.md`` and ``report.html`` (PNGs
embedded) with the figures, into ``RUN/report/`` unless ``--out`` says
otherwise. The maps redraw the deepest analysed snapshot with the options its
analysis document records (alpha, the readings of Section V, the region), and
must find that document's chains.
"""

from __future__ import annotations

import base64
import html
import re
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .figures import paper
from analysis.errors import InputError
from analysis.region import under_punch_box
from analysis.runs.folder import analysis_path, read_snapshot_file, read_state, scene_file, snapshot_path
from analysis.runs.runner import AnalysisOptions
from analysis.stats import isolated_or_pairs, outside_chain_counts, strong_components
from workflow.contact import WALTON_BRAUN

from .environment import SOFTWARE, installed_versions, python_and_machine
from .report_tracks import tracks_section
from .run import Run

PAPER = {
    "chain_fraction_of_high_stress": "about 0.5 ('approximately half of the particles in the strong network')",
    "mean_length": "4.55 to 4.75, no pattern with depth (Fig. 14)",
    "n_chains": "falls as the punch advances (Fig. 13)",
    "decay_length": "exponential distribution for lengths up to about 11 (Fig. 15)",
}
TABLE = (
    ("n_particles", "particles", "{:.0f}"),
    ("fraction_high_stress", "highly stressed %", "{:.1%}"),
    ("fraction_in_chains", "in chains %", "{:.1%}"),
    ("chain_fraction_of_high_stress", "in chains / highly stressed", "{:.3f}"),
    ("n_chains", "chains", "{:.0f}"),
    ("mean_length", "mean length", "{:.2f}"),
    ("decay_length", "decay length", "{:.2f}"),
    ("punch_force", "punch force (N)", "{:.3g}"),
)
"""Rows of the per-depth table: statistic, heading, format of one run's value (counts are whole numbers)."""
PAPER_OUTSIDE_CHAINS = ("most of these highly stressed particles which are currently not part of any force chain "
                        "exist either as a single particle in isolation or as isolated pairs")
"""Section VI of the paper on the strong network outside the chains (with Fig. 5)."""
OUTSIDE_CLASSES = (("isolated", "isolated"), ("pairs", "in isolated pairs"), ("larger", "in clusters of 3 or more"))
"""The classes of `analysis.stats.outside_chain_counts` and the report's words for them."""
MEAN_DIGITS = {"n_particles": "{:.1f}", "n_chains": "{:.1f}"}
"""Formats of seed means and spreads where they differ from one run's (a mean count has a fraction)."""


def _run_statistics(documents: list[dict]) -> dict[float, dict]:
    """Stats of each analysed depth (fraction of bed height), from the documents of RUN/analysis/depth-*.json."""
    return {
        round(document["depth"], 6): {**document["stats"], "lengths": [len(c) for c in document["chains"]]}
        for document in documents
    }


def _number(value: float) -> str:
    """`value` as a command-line argument that reads back exactly: ``30``, ``0.0127``."""
    value = float(value)
    return str(int(value)) if value.is_integer() else repr(value)


def _analyze_flags(options: AnalysisOptions) -> list[str]:
    """The arguments of ``forcechains analyze RUN`` that give `options` (`--alpha` first, then what is not the default)."""
    flags = ["--alpha", _number(options.alpha)]
    if options.branching != "paper":
        flags += ["--branching", options.branching]
    if not options.mean_filter:
        flags.append("--no-mean-filter")
    if options.step3 != "walk":
        flags += ["--step3", options.step3]
    if options.start != "stress":
        flags += ["--start-order", options.start]
        if options.start == "random":
            flags += ["--start-seed", str(options.start_seed)]
    if options.strong_bands != 1:
        flags += ["--strong-bands", str(options.strong_bands)]
    if options.volume != "auto":
        flags += ["--volume", options.volume]
    if options.region is not None:
        flags += ["--region", ",".join(_number(v) for corners in zip(*options.region) for v in corners)]
        if options.follow_punch:
            flags.append("--follow-punch")
    return flags


def _analysis_options(folders: list[Path], documents: list[list[dict]], alpha: float | None) -> AnalysisOptions:
    """The one set of options every analysis of `folders` was made with (`AnalysisOptions.from_document`).

    Raises
    ------
    InputError
        When the analyses differ in options, or `alpha` is given and is not theirs: one line each,
        with the ``forcechains analyze`` commands that would make them agree.
    """
    used: dict[AnalysisOptions, list[Path]] = {}
    for folder, folder_documents in zip(folders, documents):
        for document in folder_documents:
            used.setdefault(AnalysisOptions.from_document(document), []).append(folder)
    if len(used) > 1:
        made = "; ".join(f"{', '.join(sorted({str(f) for f in where}))} with {' '.join(_analyze_flags(options))}"
                         for options, where in used.items())
        raise InputError(f"the analyses were made with different options ({made}): re-analyse every RUN alike "
                         "(`forcechains analyze RUN --alpha ...`) before reporting them together")
    options = next(iter(used))
    if alpha is not None and alpha != options.alpha:
        again = "; ".join(f"`forcechains analyze {folder} {' '.join(_analyze_flags(replace(options, alpha=alpha)))}`"
                          for folder in folders)
        raise InputError(f"--alpha {_number(alpha)}: the analysis was made with alpha = {_number(options.alpha)} deg "
                         f"and the report draws its chains; to report alpha = {_number(alpha)}, re-analyse first: {again}")
    return options


def _options_label(options: AnalysisOptions) -> str:
    """The header's words for `options`: ``alpha = 30 deg`` and the other non-default flags."""
    flags = _analyze_flags(options)[2:]
    return f"alpha = {options.alpha:g} deg" + (f", analysed with `{' '.join(flags)}`" if flags else "")


def _window_under_punch(scene: dict) -> paper.Window:
    (x0, y0), (x1, y1) = under_punch_box(scene)
    return paper.Window(x0, x1, y0, y1, "under the punch")


def _expected_depths(scene: dict) -> list[float]:
    return [round(d, 6) for d in scene.get("punch", {}).get("depths", [])]


def _mean_cell(key: str, format_: str, values: list) -> str:
    """One run's value of `key`, or the mean +- standard deviation over seeds; ``-`` where there is none.

    Adding 0.0 turns a negative zero (a punch not yet touching: -0.0 N) into 0.
    """
    values = [v + 0.0 for v in values if v is not None and not (isinstance(v, float) and np.isnan(v))]
    if not values:
        return "-"
    if len(values) == 1:
        return format_.format(values[0])
    mean_format = MEAN_DIGITS.get(key, format_)
    return f"{mean_format.format(np.mean(values))} +- {mean_format.format(np.std(values, ddof=1))}"


def build_report(folders: list[Path], out: Path, alpha: float | None = None) -> Path:
    """Write the figures, ``report.md`` and ``report.html`` into `out`; return the Markdown path.

    The maps are those of the deepest analysed snapshot of the first folder,
    its chains found again with the options of its analysis document
    (`AnalysisOptions.from_document`: alpha, the readings, the region).

    Parameters
    ----------
    folders : list of Path
        Analysed run folders (several: seeds of one scene, analysed alike).
    out : Path
        Output folder (created).
    alpha : float, degrees, optional
        The search angle the analyses must have been made with (None: theirs).

    Returns
    -------
    Path
        ``out/report.md``.

    Raises
    ------
    InputError
        When a folder is not analysed, the analyses differ in options, `alpha`
        is not theirs, or the chains found again differ from the document's
        (the snapshot or the analysis changed since).
    """
    started = time.perf_counter()
    main = Run(folders[0])
    scene = main.table
    bed = main.bed_height
    documents = [list(Run(folder).analyses.values()) for folder in folders]
    options = _analysis_options(folders, documents, alpha)
    out.mkdir(parents=True, exist_ok=True)
    runs = [_run_statistics(folder_documents) for folder_documents in documents]
    depths = sorted(set().union(*runs))
    notes = []
    expected = _expected_depths(scene)
    for folder, run in zip(folders, runs):
        missing = [d for d in expected if d not in run]
        if missing:
            notes.append(f"{folder}: no snapshot (or no analysis) at depth "
                         + ", ".join(f"{100 * d:g}%" for d in missing) + "; the report shows the others.")
    curves = [Run(folder).forces for folder in folders]
    for run, (curve_depth, curve_force, _) in zip(runs, curves):
        for depth, stats in run.items():
            stats["punch_force"] = float(np.interp(depth, curve_depth, curve_force)) if curve_depth.size else None

    figures = []
    deepest, snapshot, result = _deepest_chains(main, documents[0], options)
    whole, under = paper.Window.around(snapshot), _window_under_punch(scene)
    label = f"{100 * deepest:.0f}% indentation"
    for name, draw, window in (
        ("contacts-under-punch", "contacts", under), ("contacts-bed", "contacts", whole),
        ("sigma3", "sigma3", under), ("directions", "directions", under),
        ("chains-under-punch", "chains", under), ("chains-bed", "chains", whole),
    ):
        path = out / f"{name}.png"
        title = f"{window.name}, {label}"
        if draw == "contacts":
            paper.contact_network(path, snapshot, window, f"Contact forces (Fig. 2), {title}")
        elif draw == "sigma3":
            paper.sigma3_field(path, snapshot, result, window, f"Particles by |sigma3| (Fig. 4), {title}")
        elif draw == "directions":
            paper.sigma3_directions(path, snapshot, result, window, f"sigma3 directions (Fig. 5), {title}")
        else:
            paper.chain_particles(path, snapshot, result, window, f"Force chains (Figs. 10-11), {title}")
        figures.append(path)

    depth_percent = 100 * np.array(depths)
    keys = ("fraction_high_stress", "fraction_in_chains", "n_chains", "mean_length")

    def values(key):
        return np.array([[run.get(d, {}).get(key, np.nan) if run.get(d, {}).get(key) is not None else np.nan
                          for d in depths] for run in runs], dtype=float)

    means = {key: np.nanmean(values(key), axis=0) for key in keys}
    errors = {key: np.nanstd(values(key), axis=0, ddof=1) for key in keys} if len(runs) > 1 else None
    paper.evolution(out / "evolution.png", depth_percent, means, errors)
    figures.append(out / "evolution.png")
    picks = [depths[int(round(k))] for k in np.linspace(0, len(depths) - 1, min(5, len(depths)))]
    histograms = []
    for depth in picks:
        lengths = runs[0][depth]["lengths"]
        histograms.append((100 * depth, {int(k): int(c) for k, c in zip(*np.unique(lengths, return_counts=True))},
                           runs[0][depth]["decay_length"]))
    paper.length_distribution(out / "lengths.png", histograms)
    figures.append(out / "lengths.png")
    curve_depth, curve_force, _ = curves[0]
    if curve_depth.size:
        paper.punch_force(out / "punch-force.png", curve_depth * bed, curve_force, np.array(depths) * bed)
        figures.append(out / "punch-force.png")

    outside = _outside_chains_lines(runs, options, _window_outside_chains(snapshot, result, under), under, deepest)
    section, section_figures = tracks_section(folders, out)
    markdown = _markdown(folders, scene, runs, depths, figures, notes, options, time.perf_counter() - started,
                         outside, section)
    (out / "report.md").write_text(markdown)
    (out / "report.html").write_text(_html(markdown, figures + section_figures))
    return out / "report.md"


def _deepest_chains(run: Run, documents: list[dict], options: AnalysisOptions):
    """``(depth, snapshot, ForceChains)`` of the deepest analysed snapshot, found again with `options`.

    The region moves down with the punch as in `analysis.runs.runner.analyze_frame`;
    the chains must be the analysis document's.
    """
    folder = run.path
    analysed = [document for document in documents if snapshot_path(folder, document["depth"]).is_file()]
    if not analysed:
        raise InputError(f"{folder}: no analysed depth has its snapshot in the run folder")
    document = max(analysed, key=lambda d: d["depth"])
    depth, snapshot = read_snapshot_file(snapshot_path(folder, document["depth"]), run.thickness)
    shift = depth * run.bed_height if options.follow_punch else 0.0
    result = options.analyze(snapshot, run.thickness, shift=shift)
    if [chain.tolist() for chain in result.chains] != document["chains"]:
        flags = " ".join(_analyze_flags(options))
        raise InputError(f"{analysis_path(folder, depth)}: the chains of {snapshot_path(folder, depth)} found again with "
                         f"the analysis' options ({flags}) are not the document's: the snapshot or the analysis "
                         f"changed since; re-analyse: `forcechains analyze {folder} {flags}`")
    return depth, snapshot, result


def _window_outside_chains(snapshot, result, window: paper.Window) -> dict:
    """`outside_chain_counts` of the highly stressed particles in no chain whose centre lies in `window`.

    Their components are those of the whole analysed graph (`strong_components` of all of `result`'s
    highly stressed particles), so a cluster that crosses the window's edge counts at its full size.
    """
    component, sizes = strong_components(result.high_stress, snapshot.pairs)
    counted = result.high_stress & (result.chain_id < 0) & window.contains(snapshot.positions)
    return outside_chain_counts(sizes[component[counted]])


def _outside_shares(counts: list[dict]) -> str:
    """The shares of `outside_chain_counts` dicts in words (mean +- sd over several).

    ``20.4% isolated or in isolated pairs (12.3% isolated, 8.1% in isolated pairs, 79.6% in clusters of 3
    or more, of 345 highly stressed particles in no chain)``.
    """
    totals = [sum(c.values()) for c in counts]
    if not any(totals):
        return "no highly stressed particle is outside the chains"
    shares = ", ".join(
        f"{_mean_cell(key, '{:.1%}', [c[key] / t if t else None for c, t in zip(counts, totals)])} {words}"
        for key, words in OUTSIDE_CLASSES)
    return (f"{_mean_cell('share', '{:.1%}', [isolated_or_pairs(c) for c in counts])} isolated or in isolated pairs "
            f"({shares}, of {_mean_cell('n_particles', '{:.0f}', totals)} highly stressed particles in no chain)")


def _outside_chains_lines(runs, options: AnalysisOptions, window_counts: dict, window: paper.Window,
                          deepest: float) -> list[str]:
    """The report's paragraph on Section VI's sentence about the highly stressed particles outside the chains.

    The analysed bed (or region) from the analysis documents at each run's deepest depth
    (``stats["strong_network"]``, mean +- sd over seeds); the window under the punch from the first
    run's redrawn deepest snapshot (`_window_outside_chains`).
    """
    final = [run[max(run)] for run in runs]
    networks = [stats.get("strong_network") for stats in final]
    where = "analysed region" if options.region is not None else "whole bed"
    lines = ["**Highly stressed particles outside the chains.** The paper (Section VI): \"" + PAPER_OUTSIDE_CHAINS
             + "\". Here the highly stressed particles in no chain are classed by their cluster in the strong "
             "network (highly stressed particles joined by their contacts; docs/method/finding.md):", ""]
    if any(network is None for network in networks):
        lines.append(f"* {where}: the analyses predate these statistics; re-analyse (`forcechains analyze RUN`).")
    else:
        largest = _mean_cell("largest_fraction", "{:.3f}", [network["largest_fraction"] for network in networks])
        lines.append(f"* {where}, at {100 * max(runs[0]):.0f}%: "
                     + _outside_shares([network["outside_chains"] for network in networks])
                     + f"; the largest cluster holds {largest} of the highly stressed particles.")
    lines.append(f"* under the punch, at {100 * deepest:.0f}%: {_outside_shares([window_counts])}; the particles "
                 f"whose centre lies in the window of the maps (x {window.x0:.4g} to {window.x1:.4g} m, y "
                 f"{window.y0:.4g} to {window.y1:.4g} m{', first run' if len(runs) > 1 else ''}), each classed by "
                 f"its cluster in the {where}'s graph, not cut at the window's edge.")
    return lines + [""]


def _markdown(folders, scene, runs, depths, figures, notes, options, report_seconds, outside_chains=(),
              sections=()) -> str:
    """The report's Markdown; `outside_chains` (lines) follow the comparison with the paper, `sections` (lines,
    e.g. "Chains through time") come before the figures."""
    seeds = len(runs)
    lines = [f"# Force chains under a flat punch: {scene.get('scene', {}).get('name', folders[0].name)}", ""]
    lines += [f"Run folder{'s' if seeds > 1 else ''}: " + ", ".join(f"`{f}`" for f in folders)
              + (f" ({seeds} seeds: mean +- standard deviation)" if seeds > 1 else "") + f"; {_options_label(options)}.", ""]
    for note in notes:
        lines.append(f"**Missing:** {note}")
    lines += ["", "## Statistics by indentation depth", ""]
    lines.append("| depth % | " + " | ".join(name for _, name, _ in TABLE) + " |")
    lines.append("|---:|" + "---:|" * len(TABLE))
    for depth in depths:
        cells = []
        for key, _, format_ in TABLE:
            if key == "decay_length":
                value = _mean_cell(key, format_, [run[depth][key] for run in runs if depth in run])
                stderr = [run[depth]["decay_length_stderr"] for run in runs if depth in run]
                if seeds == 1 and stderr[0] is not None:
                    value += f" +- {stderr[0]:.2f}"
                cells.append(value)
            else:
                cells.append(_mean_cell(key, format_, [run[depth].get(key) for run in runs if depth in run]))
        lines.append(f"| {100 * depth:.1f} | " + " | ".join(cells) + " |")
    lines += ["", "Decay length: maximum-likelihood exponential fit of the chain lengths (particles), +- its "
              "standard error (one run) or the seed-to-seed standard deviation (several).", ""]
    lines += ["## Against the paper (Peters et al. 2005, Section VI)", "",
              "| quantity | paper | this run |", "|---|---|---|"]
    final = [run[max(run)] for run in runs]
    first = [run[min(run)] for run in runs]
    ratio = [r["chain_fraction_of_high_stress"] for run in runs for r in run.values() if r["chain_fraction_of_high_stress"]]
    mean_length = [r["mean_length"] for run in runs for r in run.values() if r["mean_length"]]
    decay = [r["decay_length"] for run in runs for r in run.values() if r["decay_length"]]
    lines.append(f"| in chains / highly stressed | {PAPER['chain_fraction_of_high_stress']} | "
                 f"{min(ratio):.2f} to {max(ratio):.2f} over depths |" if ratio else "| in chains / highly stressed | - | - |")
    lines.append(f"| mean chain length | {PAPER['mean_length']} | {min(mean_length):.2f} to {max(mean_length):.2f} |"
                 if mean_length else "| mean chain length | - | - |")
    lines.append(f"| number of chains | {PAPER['n_chains']} | {np.mean([r['n_chains'] for r in first]):.1f} at "
                 f"{100 * min(runs[0]):.0f}%, {np.mean([r['n_chains'] for r in final]):.1f} at {100 * max(runs[0]):.0f}% |")
    lines.append(f"| length distribution | {PAPER['decay_length']} | decay lengths {min(decay):.2f} to {max(decay):.2f}, "
                 f"longest chain {max(r['max_length'] for run in runs for r in run.values())} |" if decay else
                 "| length distribution | - | - |")
    lines += ["", *outside_chains]
    particles = first[0]["n_particles"]
    lines += ["Where and why this run differs from the paper:", "",
              f"* Scene size: {particles:,} particles against the paper's 38,849; a smaller bed has relatively more "
              "particles near walls and the punch, and fewer, noisier chains.",
              _contact_model_note(scene),
              "* Table I is inconsistent: 2 s at 0.0127 m/s is 0.0254 m of punch travel, 5% of the 0.508 m bed, "
              "not the 10% of Section II; this project indents to the depths of the scene file "
              "(10% by default) at the Table I speed.",
              "* The paper leaves the walk order and branch choice open; this project's exact rules are in the "
              "docs/method/finding.md.", ""]
    lines += list(sections)
    lines += ["## Figures", ""]
    lines += [f"![{figure.stem}]({figure.name})" for figure in figures]
    source = scene_file(folders[0])
    lines += ["", f"## Scene (`{source.name}`)", "", "```toml", source.read_text().strip(), "```", ""]
    lines += ["## Software and timing", ""]
    lines += [f"* {version}" for version in installed_versions(SOFTWARE)]
    lines.append(f"* {python_and_machine()}")
    for folder in folders:
        seconds = (read_state(folder) or {}).get("wall_seconds", {})
        if seconds:
            lines.append(f"* wall time of `{folder.name}`: " + ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items()))
    lines.append(f"* this report: {report_seconds:.1f} s")
    return "\n".join(lines) + "\n"


def _contact_model_note(scene: dict) -> str:
    """The report's line on how the run's contact law stands to the paper's (Walton-Braun)."""
    if scene.get("contact", {}).get("model") == WALTON_BRAUN:
        return ("* Contact model: the paper's Walton-Braun hysteresis (LIGGGHTS edinburgh/stiffness, no dashpot), "
                "except that a contact unloaded into its force-free gap reloads from the lowest overlap it reached "
                "(docs/engines/walton-braun.md, also for the disk thickness its time step needs).")
    return ("* Contact model: LAMMPS `pair granular` with a restitution coefficient stands in for the paper's "
            "Walton-Braun loading/unloading hysteresis (ratio 0.1 taken as restitution e = sqrt(0.1)): energy is "
            "lost as in the paper, but no permanent plastic overlap builds up.")


def _html(markdown: str, figures: list[Path]) -> str:
    """A self-contained HTML page of the Markdown report, PNGs embedded as data URIs."""
    embedded = {f.name: base64.b64encode(f.read_bytes()).decode() for f in figures}
    body, table, code = [], [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            body.append("</pre>" if code else "<pre>")
            code = not code
            continue
        if code:
            body.append(html.escape(line))
            continue
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if not all(re.fullmatch(r"-+:?", c) for c in cells):
                tag = "th" if not table else "td"
                table.append("<tr>" + "".join(f"<{tag}>{_inline(c)}</{tag}>" for c in cells) + "</tr>")
            continue
        if table:
            body.append("<table>" + "".join(table) + "</table>")
            table = []
        image = re.fullmatch(r"!\[(.*)\]\((.*)\)", line)
        if image:
            body.append(f'<p><img alt="{html.escape(image.group(1))}" src="data:image/png;base64,{embedded[image.group(2)]}"></p>')
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif line.startswith("* "):
            body.append(f"<li>{_inline(line[2:])}</li>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if table:
        body.append("<table>" + "".join(table) + "</table>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}")
    return f"<!doctype html><html><head><meta charset='utf-8'><style>{style}</style></head><body>{''.join(body)}</body></html>\n"


def _inline(text: str) -> str:
    text = html.escape(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", text)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", text)
