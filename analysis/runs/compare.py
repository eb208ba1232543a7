"""Two analyses of the same scene side by side (`forcechains compare A B`).

A and B are each a run folder analysed by `forcechains analyze RUN` (its
``analysis/depth-*.json``) or one JSON file written by `forcechains analyze
--json`. Run folders are matched depth by depth; two JSON files make one
pair. For every pair: the chain statistics side by side, a two-sample test
of the chain-length distributions, and, where particle ids match, the
per-particle agreement (Jaccard index) of the strong network and of chain
membership.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy import stats as scipy_stats

from ..errors import InputError
from ..stats import isolated_or_pairs
from .folder import read_analysis, read_run_analyses

STATISTICS = (
    ("fraction_high_stress", "highly stressed"),
    ("fraction_in_chains", "in chains"),
    ("chains_per_particle", "chains per particle"),
    ("mean_length", "mean length"),
    ("decay_length", "decay length"),
)
"""The chain statistics side by side (key in `compare_pair`'s ``a`` and ``b``, heading); also the cells of
`forcechains.crosscheck`."""
STRONG_NETWORK_STATISTICS = (
    ("strong_largest_fraction", "largest strong cluster"),
    ("outside_isolated_or_pairs", "outside chains: isolated or pairs"),
)
"""The strong network's structure side by side (`_statistics`)."""
TABLE = STATISTICS + STRONG_NETWORK_STATISTICS
"""Columns of the comparison table and panels of its figure."""


def load_analyses(path: Path) -> dict[str, dict]:
    """Analysis documents by label: the depth in % for a run folder, the file name for a JSON file."""
    if path.is_dir():
        return {f"{100 * doc['depth']:.2f}%": doc for doc in read_run_analyses(path)}
    return {path.name: read_analysis(path)}


def jaccard(a: set, b: set) -> float | None:
    """|A & B| / |A | B|, None when both are empty."""
    union = len(a | b)
    return len(a & b) / union if union else None


def compare_pair(a: dict, b: dict) -> dict:
    """Statistics of two analyses, the length-distribution tests and the Jaccard indices.

    Returns
    -------
    dict
        ``a`` and ``b`` (the statistics of `TABLE`, plus
        ``decay_length_stderr``; see `_statistics`), ``ks_statistic`` and ``ks_pvalue``
        (two-sample Kolmogorov-Smirnov on the chain lengths; conservative for
        integer lengths), ``chi2_pvalue`` (chi-square on the length
        histograms, lengths pooled from the longest down until every expected
        count is at least 5), and ``jaccard_high_stress``,
        ``jaccard_in_chains`` where both have the same particle ids (else None).
    """
    lengths_a = [len(chain) for chain in a["chains"]]
    lengths_b = [len(chain) for chain in b["chains"]]
    result = {"a": _statistics(a), "b": _statistics(b)}
    if lengths_a and lengths_b:
        ks = scipy_stats.ks_2samp(lengths_a, lengths_b)
        result["ks_statistic"], result["ks_pvalue"] = float(ks.statistic), float(ks.pvalue)
    else:
        result["ks_statistic"] = result["ks_pvalue"] = None
    result["chi2_pvalue"] = _chi2_pvalue(lengths_a, lengths_b)
    ids_a, ids_b = a["particles"]["id"], b["particles"]["id"]
    if sorted(ids_a) == sorted(ids_b):
        result["jaccard_high_stress"] = jaccard(_members(a, "high_stress"), _members(b, "high_stress"))
        result["jaccard_in_chains"] = jaccard(_members(a, "chain"), _members(b, "chain"))
    else:
        result["jaccard_high_stress"] = result["jaccard_in_chains"] = None
    return result


def _statistics(document: dict) -> dict:
    """The `TABLE` statistics of one analysis document, and ``decay_length_stderr``.

    Beside the document's own statistics: ``chains_per_particle``;
    ``strong_largest_fraction``, the share of the strong network in its
    largest connected cluster; ``outside_isolated_or_pairs``, the share of
    the highly stressed particles in no chain that are isolated or in
    isolated pairs (Section VI's "single particle in isolation or ...
    isolated pairs"; None when there are none). Both are None for a
    document made before ``stats["strong_network"]`` existed.
    """
    stats = document["stats"]
    values = {key: stats.get(key) for key, _ in STATISTICS if key != "chains_per_particle"}
    values["chains_per_particle"] = stats["n_chains"] / stats["n_particles"]
    network = stats.get("strong_network")
    values["strong_largest_fraction"] = None if network is None else network["largest_fraction"]
    values["outside_isolated_or_pairs"] = None if network is None else isolated_or_pairs(network["outside_chains"])
    values["decay_length_stderr"] = stats.get("decay_length_stderr")
    return values


def _members(document: dict, key: str) -> set:
    particles = document["particles"]
    if key == "chain":
        return {i for i, chain in zip(particles["id"], particles["chain"]) if chain >= 0}
    return {i for i, flag in zip(particles["id"], particles[key]) if flag}


def _chi2_pvalue(lengths_a: list[int], lengths_b: list[int]) -> float | None:
    if not lengths_a or not lengths_b:
        return None
    top = max(max(lengths_a), max(lengths_b))
    table = np.array([np.bincount(lengths_a, minlength=top + 1), np.bincount(lengths_b, minlength=top + 1)])[:, 3:]
    # Pool the tail into its neighbour until every expected count is >= 5.
    while table.shape[1] > 1:
        expected = table.sum(axis=1, keepdims=True) * table.sum(axis=0) / table.sum()
        if expected[:, -1].min() >= 5:
            break
        table = np.column_stack([table[:, :-2], table[:, -2:].sum(axis=1)])
    table = table[:, table.sum(axis=0) > 0]
    if table.shape[1] < 2:
        return None
    return float(scipy_stats.chi2_contingency(table).pvalue)


def compare(a_path: Path, b_path: Path) -> dict:
    """Compare two analyses (run folders or JSON files); pairs keyed by depth or file names.

    What ``forcechains compare A B`` prints (as `markdown`) and writes.

    Parameters
    ----------
    a_path, b_path : Path
        Each a run folder analysed by ``forcechains analyze RUN`` (its
        ``analysis/depth-*.json``, matched depth by depth) or one JSON file
        of ``forcechains analyze --json`` (or `analysis.runs.folder.write_analysis`);
        two JSON files make one pair.

    Returns
    -------
    dict
        ``a``, ``b`` (the paths as given) and ``pairs``: label -> the
        comparison of one pair (`compare_pair`): the statistics of each side
        (``a``, ``b``), ``ks_statistic``, ``ks_pvalue``, ``chi2_pvalue`` of
        the chain lengths, and ``jaccard_high_stress``, ``jaccard_in_chains``
        where both have the same particle ids (else None).

    Raises
    ------
    InputError
        When a path cannot be read as an analysis, or two run folders have
        no depth in common.

    Examples
    --------
    One packing analysed at two search angles (eqs. 6-7): the same strong
    network (eq. 5 does not depend on alpha), fewer particles in chains at 30
    degrees.

    >>> from pathlib import Path
    >>> import numpy as np
    >>> import forcechains
    >>> from analysis.runs.compare import compare, markdown
    >>> from analysis.runs.folder import write_analysis
    >>> from analysis.testing import random_packing
    >>> snapshot = random_packing(np.random.default_rng(1), 8, 8, touching=True)
    >>> for alpha in (45, 30):
    ...     write_analysis(Path(f"alpha{alpha}.json"), forcechains.find_force_chains(snapshot, alpha=alpha))
    >>> comparison = compare(Path("alpha45.json"), Path("alpha30.json"))
    >>> pair = comparison["pairs"]["alpha45.json / alpha30.json"]
    >>> pair["jaccard_high_stress"], pair["jaccard_in_chains"]
    (1.0, 0.75)
    >>> pair["a"]["fraction_in_chains"], pair["b"]["fraction_in_chains"]
    (0.125, 0.09375)
    >>> print(markdown(comparison).splitlines()[0])
    # Comparison: A = `alpha45.json`, B = `alpha30.json`
    """
    a, b = load_analyses(a_path), load_analyses(b_path)
    if len(a) == 1 and len(b) == 1:
        (label_a, doc_a), (label_b, doc_b) = next(iter(a.items())), next(iter(b.items()))
        return {"a": str(a_path), "b": str(b_path), "pairs": {f"{label_a} / {label_b}": compare_pair(doc_a, doc_b)}}
    common = [label for label in a if label in b]
    if not common:
        raise InputError(f"{a_path} and {b_path} have no snapshot depth in common")
    return {"a": str(a_path), "b": str(b_path), "pairs": {label: compare_pair(a[label], b[label]) for label in common}}


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}g}"


def markdown(comparison: dict) -> str:
    """The comparison as Markdown tables, one row per pair.

    Parameters
    ----------
    comparison : dict
        The result of `compare`.

    Returns
    -------
    str
        Two tables (the statistics of A and B side by side; the tests and
        Jaccard indices) and a line saying what the tests are.
    """
    lines = [f"# Comparison: A = `{comparison['a']}`, B = `{comparison['b']}`", ""]
    header = "| snapshot | " + " | ".join(f"{name} A | {name} B" for _, name in TABLE) + " |"
    lines += [header, "|" + "---|" * (1 + 2 * len(TABLE))]
    for label, pair in comparison["pairs"].items():
        cells = []
        for key, _ in TABLE:
            for side in ("a", "b"):
                text = _number(pair[side][key])
                if key == "decay_length" and pair[side]["decay_length_stderr"] is not None:
                    text += f" +- {_number(pair[side]['decay_length_stderr'], 2)}"
                cells.append(text)
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "| snapshot | KS statistic | KS p | chi-square p | Jaccard strong network | Jaccard in chains |",
              "|---|---|---|---|---|---|"]
    for label, pair in comparison["pairs"].items():
        lines.append(
            f"| {label} | {_number(pair['ks_statistic'])} | {_number(pair['ks_pvalue'])} | "
            f"{_number(pair['chi2_pvalue'])} | {_number(pair['jaccard_high_stress'])} | {_number(pair['jaccard_in_chains'])} |"
        )
    lines += ["", "KS: two-sample Kolmogorov-Smirnov test of the chain-length distributions (conservative for "
              "integer lengths); chi-square: the length histograms, tail pooled to expected counts >= 5. "
              "Jaccard: |A & B| / |A | B| of the particle ids, where both analyses have the same particles."]
    return "\n".join(lines) + "\n"
