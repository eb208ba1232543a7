"""`forcechains compare`: statistics side by side, tests, Jaccard."""

import json
import subprocess
import sys

import numpy as np

from analysis import find_force_chains
from analysis.runs.compare import compare, jaccard
from analysis.runs.folder import write_analysis as write_document
from analysis.testing import random_packing


def write_analysis(path, result, depth=None):
    write_document(path, result.to_json() | ({} if depth is None else {"depth": depth}))


def test_compare_two_json_analyses(tmp_path):
    snap = random_packing(np.random.default_rng(3), 12, 12)
    write_analysis(tmp_path / "a.json", find_force_chains(snap, alpha=45.0))
    write_analysis(tmp_path / "b.json", find_force_chains(snap, alpha=30.0))
    write_analysis(tmp_path / "same.json", find_force_chains(snap, alpha=45.0))
    pair = next(iter(compare(tmp_path / "a.json", tmp_path / "b.json")["pairs"].values()))
    assert pair["jaccard_high_stress"] == 1.0  # alpha does not change the strong network
    assert pair["jaccard_in_chains"] < 1.0
    assert pair["a"]["fraction_in_chains"] > pair["b"]["fraction_in_chains"]
    same = next(iter(compare(tmp_path / "a.json", tmp_path / "same.json")["pairs"].values()))
    assert same["jaccard_in_chains"] == 1.0 and same["ks_statistic"] == 0.0 and same["ks_pvalue"] == 1.0


def test_compare_run_folders_by_depth_and_cli(tmp_path):
    for name, alpha in (("run_a", 45.0), ("run_b", 40.0)):
        (tmp_path / name / "analysis").mkdir(parents=True)
        for k, depth in enumerate((0.0, 0.01)):
            snap = random_packing(np.random.default_rng(k), 10, 10)
            write_analysis(tmp_path / name / "analysis" / f"depth-{depth:.4f}.json", find_force_chains(snap, alpha=alpha), depth)
    out = tmp_path / "cmp.md"
    done = subprocess.run([sys.executable, "-m", "forcechains", "compare", str(tmp_path / "run_a"), str(tmp_path / "run_b"),
                           "--out", str(out), "--json", str(tmp_path / "cmp.json")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert set(json.loads((tmp_path / "cmp.json").read_text())["pairs"]) == {"0.00%", "1.00%"}
    assert "| 1.00% |" in out.read_text() and out.with_suffix(".png").stat().st_size > 1000
    missing = subprocess.run([sys.executable, "-m", "forcechains", "compare", str(tmp_path), str(tmp_path / "run_b")],
                             capture_output=True, text=True)
    assert missing.returncode == 2 and "run `forcechains analyze" in missing.stderr and "Traceback" not in missing.stderr


def test_jaccard():
    assert jaccard({1, 2, 3}, {2, 3, 4}) == 0.5
    assert jaccard(set(), set()) is None
