"""The sphere-volume reading of eq. (1) (issue 22): ``--volume disk|sphere``, recorded in the documents.

A one-particle analytic case on both implementations, the fast path against
the reference on hypothesis packings, and the command line: ``--volume
sphere`` on 2D data records ``"volume": "sphere"`` and scales sigma3 by the
ratio of the volumes; the default document is unchanged; a run folder's
analysis reads the option back, and the report redraws with it.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import Snapshot, find_force_chains
from analysis.reference import reference_force_chains
from analysis.runs.folder import analysis_path, read_analysis
from analysis.runs.runner import AnalysisOptions, analyze_run
from analysis.testing import random_packing
from tests.support.builders import write_csv_files
from forcechains.cli import main
from tests.support.builders import build_run

THICKNESS = 0.0254
"""Disk thickness of the disk reading, m."""


def squeezed_disk(radius: float, force: float) -> Snapshot:
    """One disk of `radius` (m) at the origin between two walls pressing it along y with `force` (N)."""
    return Snapshot(
        ids=[7], positions=[[0.0, 0.0]], radii=[radius], pairs=np.zeros((0, 2), dtype=np.int64),
        forces=np.zeros((0, 2)), wall_particles=[0, 0], wall_ids=[-1, -3],
        wall_forces=[[0.0, force], [0.0, -force]], wall_points=[[0.0, -radius], [0.0, radius]],
    ).validate()


def volumes(snapshot: Snapshot, rule: str) -> np.ndarray:
    """V of eq. (1), m^3: pi r^2 t for ``"disk"``, 4/3 pi r^3 for ``"sphere"``."""
    r = snapshot.radii
    return math.pi * r**2 * THICKNESS if rule == "disk" else 4.0 / 3.0 * math.pi * r**3


@pytest.mark.parametrize("volume", ["disk", "auto", "sphere"])
def test_one_squeezed_disk(volume):
    # Eq. (1): each wall force F acts at the arm r towards it, f_y r_y = -F r twice, so
    # sigma_yy = -2 F r / V (compression negative, tension positive) and sigma_xx = 0,
    # with V = pi r^2 t for a disk (the 2D default) and 4/3 pi r^3 for a sphere.
    radius, force = 0.003, 2.5
    snapshot = squeezed_disk(radius, force)
    sigma3 = -2.0 * force * radius / volumes(snapshot, "sphere" if volume == "sphere" else "disk")[0]
    fast = find_force_chains(snapshot, volume=volume, thickness=THICKNESS)
    for result in (fast, reference_force_chains(snapshot, volume=volume, thickness=THICKNESS)):
        assert result.sigma3[0] == pytest.approx(sigma3, rel=1e-14)
        assert result.sigma1[0] == pytest.approx(0.0, abs=1e-12 * abs(sigma3))
        assert np.allclose(np.abs(result.direction[0]), [0.0, 1.0])
    assert list(fast.to_json()) == ["alpha", *(["volume"] if volume == "sphere" else []), "stats", "chains",
                                    "particles"]
    assert fast.volume == ("sphere" if volume == "sphere" else "auto")


def test_one_squeezed_disk_sphere_against_disk():
    snapshot = squeezed_disk(0.002, 1.0)
    disk = find_force_chains(snapshot, thickness=THICKNESS)
    sphere = find_force_chains(snapshot, volume="sphere", thickness=THICKNESS)
    ratio = volumes(snapshot, "disk")[0] / volumes(snapshot, "sphere")[0]
    assert sphere.sigma3[0] == pytest.approx(disk.sigma3[0] * ratio, rel=1e-14)
    assert (disk.volume, sphere.volume) == ("auto", "sphere")
    assert sphere.to_json()["volume"] == "sphere" and "volume" not in disk.to_json()


packings = st.builds(
    lambda seed, nx, ny, d, walls, points, lattice: random_packing(np.random.default_rng(seed), nx, ny, d, walls,
                                                                   points, lattice=lattice),
    seed=st.integers(0, 2**32 - 1), nx=st.integers(1, 9), ny=st.integers(2, 9), d=st.sampled_from([2, 3]),
    walls=st.booleans(), points=st.booleans(), lattice=st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(snapshot=packings, volume=st.sampled_from(["sphere", "disk"]), alpha=st.sampled_from([30.0, 45.0, 90.0]))
def test_fast_path_equals_the_reference(snapshot, volume, alpha):
    fast = find_force_chains(snapshot, alpha=alpha, volume=volume, thickness=THICKNESS)
    ref = reference_force_chains(snapshot, alpha=alpha, volume=volume, thickness=THICKNESS)
    scale = np.abs(ref.sigma).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(fast.sigma - ref.sigma) <= 1e-12 * scale)
    assert np.allclose(fast.sigma3, ref.sigma3, rtol=1e-12, atol=0)
    assert np.array_equal(fast.high_stress, ref.high_stress)
    assert np.array_equal(fast.chain_id, ref.chain_id)
    assert [chain.tolist() for chain in fast.chains] == ref.chains
    auto = find_force_chains(snapshot, alpha=alpha, thickness=THICKNESS)
    own = "disk" if snapshot.dimension == 2 else "sphere"
    force_moments = fast.sigma * volumes(snapshot, volume)[:, None, None]  # sum of f (outer) r: N m
    np.testing.assert_allclose(force_moments, auto.sigma * volumes(snapshot, own)[:, None, None], rtol=1e-12,
                               atol=1e-12 * np.abs(force_moments).max())
    assert fast.readings() == ({} if volume == own else {"volume": volume})



def analyze_csv(tmp_path, snapshot, name, *options) -> tuple[str, dict]:
    """``forcechains analyze --particles --contacts --json ... OPTIONS`` in this process: the text and the document."""
    particles, contacts = write_csv_files(tmp_path, snapshot)
    out = tmp_path / f"{name}.json"
    assert main(["analyze", "--particles", str(particles), "--contacts", str(contacts), "--json", str(out),
                 *options]) == 0
    return out.read_text(), json.loads(out.read_text())


def test_cli_volume_sphere_is_recorded_and_scales_sigma3(tmp_path, capsys):
    snapshot = random_packing(np.random.default_rng(5), 9, 9, walls=False, touching=True)
    thickness = ["--thickness", str(THICKNESS)]
    default_text, default = analyze_csv(tmp_path, snapshot, "default", *thickness)
    disk_text, _ = analyze_csv(tmp_path, snapshot, "disk", *thickness, "--volume", "disk")
    sphere_text, sphere = analyze_csv(tmp_path, snapshot, "sphere", *thickness, "--volume", "sphere")
    capsys.readouterr()
    assert "volume" not in default and default_text == disk_text  # today's document, byte for byte
    assert default_text == json.dumps(find_force_chains(snapshot, thickness=THICKNESS).to_json())
    assert list(sphere) == ["alpha", "volume", "stats", "chains", "particles"] and sphere["volume"] == "sphere"
    ratio = volumes(snapshot, "disk") / volumes(snapshot, "sphere")
    np.testing.assert_allclose(sphere["particles"]["sigma3"], np.array(default["particles"]["sigma3"]) * ratio,
                               rtol=1e-12)
    assert sphere["particles"]["id"] == default["particles"]["id"]


def test_cli_volume_follows_the_other_readings(tmp_path, capsys):
    snapshot = random_packing(np.random.default_rng(6), 6, 6, walls=False, touching=True)
    _, document = analyze_csv(tmp_path, snapshot, "both", "--volume", "sphere", "--step3", "literal", "--branching",
                              "all")
    capsys.readouterr()
    assert list(document) == ["alpha", "step3", "branching", "volume", "stats", "chains", "particles"]


def test_cli_refuses_an_unknown_volume(tmp_path, capsys):
    snapshot = random_packing(np.random.default_rng(6), 4, 4, walls=False, touching=True)
    particles, contacts = write_csv_files(tmp_path, snapshot)
    with pytest.raises(SystemExit) as exit_:
        main(["analyze", "--particles", str(particles), "--contacts", str(contacts), "--volume", "cube"])
    error = capsys.readouterr().err
    assert exit_.value.code == 2 and "--volume: invalid choice: 'cube'" in error and "'sphere'" in error


def test_run_folder_documents_read_back_and_the_report_redraws_with_it(tmp_path, capsys):
    run = build_run(tmp_path / "run")
    options = AnalysisOptions(volume="sphere")
    analyze_run(run, options)
    document = read_analysis(analysis_path(run, 0.02))
    assert document["volume"] == "sphere"
    assert AnalysisOptions.from_document(document) == options
    assert main(["report", str(run)]) == 0  # its maps must find the document's chains again: with spheres
    header = (run / "report" / "report.md").read_text().split("\n")[2]
    assert "; alpha = 45 deg, analysed with `--volume sphere`." in header
    analyze_run(run)
    assert "volume" not in read_analysis(analysis_path(run, 0.02))
    assert AnalysisOptions.from_document(read_analysis(analysis_path(run, 0.02))) == AnalysisOptions()
