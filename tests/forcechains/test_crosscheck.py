"""Cross-checks of the two engines on the engine-matched contact model.

1. Same state, same forces: one compressed bed of 200 disks (a jittered
   square grid whose pitch is below the largest diameters: about half the
   neighbours, the walls and the punch overlap), at rest, loaded into
   LAMMPS and LIGGGHTS; after ``run 0`` every contact must be in both, with
   the same force to 1e-9 relative (kn delta: nothing else acts at rest).
   After one step (dashpot, tangential and rolling springs at work) the
   forces must still agree closely.
3. The dumps of a LIGGGHTS run read through the generic readers
   (`analysis.io.liggghts`, `analysis.io.lammps`) give the run folder's snapshot.

2. Same scene, same statistics (slow): `forcechains.crosscheck` on the
   default scene with the matched model, 3 seeds per engine.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.support import ROOT

from workflow.lammps.state import evaluate_state as lammps_state
from workflow.liggghts.state import evaluate_state as liggghts_state

from tests.support.workflow import (
    assert_run_equals_generic_readers,
    keyed_pairs,
    keyed_walls,
    read_matched_scene,
    variant,
)

pytestmark = pytest.mark.engine("lammps", "liggghts")

COLUMNS, ROWS = 20, 10
RADII = (1.8e-3, 2.0e-3)
PITCH = 3.75e-3  # below 2 x 2.0e-3: pairs of large disks overlap, pairs of small ones do not
STATIC_TOLERANCE = 1e-9
ONE_STEP_TOLERANCE = 1e-6
MATCHED_TABLES = {"contact": {"model": "matched", "tangential_damping": 0.0}, "rolling": {"friction": 0.1}}


def matched_scene(folder: Path, **tables):
    """The tiny scene on the matched model, in a box of `COLUMNS` x `PITCH`."""
    base = {
        **{table: dict(values) for table, values in MATCHED_TABLES.items()},
        "box": {"width": COLUMNS * PITCH},
        "particles": {"radius_min": RADII[0], "radius_max": RADII[1], "count": COLUMNS * ROWS},
    }
    for table, values in tables.items():
        base.setdefault(table, {}).update(values)
    path = variant(folder / "scene.toml", drop=("rolling",), **base)
    return read_matched_scene(path)


def compressed_bed(seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Centres (N, 2) and radii (N,) of a jittered square grid tighter than the disks."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(*RADII, COLUMNS * ROWS)
    k = np.arange(COLUMNS * ROWS)
    centres = np.column_stack([(k % COLUMNS + 0.5) * PITCH, (k // COLUMNS + 0.5) * PITCH])
    centres += rng.uniform(-0.05, 0.05, centres.shape) * PITCH
    return centres, radii


def punch_face(scene, centres: np.ndarray, radii: np.ndarray) -> float:
    """A punch face low enough to overlap the top disks under it."""
    under = np.abs(centres[:, 0] - 0.5 * scene.box.width) < 0.5 * scene.punch.width + radii
    return float(np.max((centres[:, 1] + radii)[under])) - 0.3 * RADII[0]


def relative_difference(a: dict, b: dict) -> float:
    """Largest |a - b| / |a| over the keys of `a`."""
    return max(np.linalg.norm(a[k] - b[k]) / np.linalg.norm(a[k]) for k in a)


@pytest.fixture(scope="module")
def engines(tmp_path_factory):
    """The compressed bed in both engines: snapshots after 0 and 1 steps."""
    root = tmp_path_factory.mktemp("crosscheck")
    scene, law = matched_scene(root)
    centres, radii = compressed_bed()
    y0 = punch_face(scene, centres, radii)
    return {
        steps: (
            lammps_state(scene, law, root / f"lammps-{steps}", centres, radii, y0, steps),
            liggghts_state(scene, law, root / f"liggghts-{steps}", centres, radii, y0, steps),
        )
        for steps in (0, 1)
    }


def test_bed_has_every_kind_of_contact(engines):
    lammps, _ = engines[0]
    assert len(lammps.pairs) > 150
    assert {-1, -2, -3} <= set(lammps.wall_ids.tolist())


def test_same_state_same_pair_contacts_and_forces(engines):
    lammps, liggghts = engines[0]
    a, b = keyed_pairs(lammps), keyed_pairs(liggghts)
    assert sorted(a) == sorted(b)
    assert relative_difference(a, b) < STATIC_TOLERANCE


def test_same_state_same_wall_contacts_and_forces(engines):
    lammps, liggghts = engines[0]
    a, b = keyed_walls(lammps), keyed_walls(liggghts)
    assert sorted(a) == sorted(b)
    assert relative_difference(a, b) < STATIC_TOLERANCE


def test_static_forces_are_kn_delta(engines):
    """At rest each contact force is kn x overlap along the line of centres."""
    _, liggghts = engines[0]
    i, j = liggghts.pairs.T
    branch = liggghts.positions[i] - liggghts.positions[j]
    distance = np.linalg.norm(branch, axis=1)
    expected = 5.25e5 * (liggghts.radii[i] + liggghts.radii[j] - distance)[:, None] * branch / distance[:, None]
    assert np.allclose(liggghts.forces, expected, rtol=1e-9, atol=0)


def test_one_step_forces_agree(engines):
    """After one step (then a set-up in both) the dashpot and the tangential spring act: same forces.

    Disks hit by 200 N in one step move at 2 m/s, so the dashpots are a
    fifth of the forces here: the set-up (``run 0``) makes both engines
    evaluate every contact, walls included, from the same full-step
    velocities (and both evaluate the moving punch as if at rest there).
    """
    lammps, liggghts = engines[1]
    a, b = keyed_pairs(lammps), keyed_pairs(liggghts)
    assert sorted(a) == sorted(b)
    assert relative_difference(a, b) < ONE_STEP_TOLERANCE
    a, b = keyed_walls(lammps), keyed_walls(liggghts)
    assert sorted(a) == sorted(b)
    assert relative_difference(a, b) < ONE_STEP_TOLERANCE


# -- cross-check 3: the run folder against the generic readers -----------------------------------


@pytest.fixture(scope="module")
def short_run(tmp_path_factory) -> tuple[Path, object]:
    """A LIGGGHTS run of the tiny matched scene to 2% depth."""
    from workflow.engine import Options
    from workflow.liggghts.run import simulate

    root = tmp_path_factory.mktemp("short-run")
    path = variant(root / "scene.toml", drop=("rolling",), **MATCHED_TABLES, punch={"depths": [0.0, 0.01, 0.02]})
    scene, matched = read_matched_scene(path)
    simulate(scene, root / "run", options=Options(progress=False))
    return root / "run", scene


def test_run_folder_equals_the_generic_readers(short_run):
    folder, scene = short_run
    assert_run_equals_generic_readers(folder, scene)


# -- cross-check 2: the same scene, the same statistics (slow) ----------------------------------


@pytest.mark.slow
def test_engines_agree_on_chain_statistics():
    """The default scene on the matched model, seeds 1-3 per engine (about 20 minutes on 2 cores).

    Where the engines agree, the difference of two 3-seed means is within
    the larger seed-to-seed standard deviation for about 85% of the (depth,
    statistic) cells; we ask for two thirds. The runs stay in
    ``runs/crosscheck`` (finished ones are not rerun).
    """
    from forcechains.crosscheck import crosscheck
    from workflow.scene import Contact

    if "model" not in Contact.__dataclass_fields__:
        pytest.skip('the LAMMPS route has no [contact] model = "matched" yet (diff to workflow/scene.py pending)')
    root = ROOT
    out = root / "runs" / "crosscheck"
    out.mkdir(parents=True, exist_ok=True)
    scene = root / "inputs" / "punch-default-matched.toml"
    if not scene.exists():
        scene = variant(out / "punch-default-matched.toml", base="punch-default", drop=("rolling",), **MATCHED_TABLES)
    summary = crosscheck(scene, out, [1, 2, 3])
    assert summary["agreeing"] >= 2 / 3 * summary["cells"], (out / "crosscheck.md").read_text()
