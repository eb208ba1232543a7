"""The Walton-Braun contact law (``[contact] model = "walton-braun"``) in LIGGGHTS: law, rebound, bed, guard, files.

Real LIGGGHTS runs, small (`walton_braun_runs`): two disks through a
prescribed approach-retreat cycle (about 3,600 steps of two atoms), free
collisions (64 disks), and the tiny bed (about 370 disks after levelling)
run by the project through every phase with its pairs traced, about 15 s
on one core. The guard and refusal tests need no engine.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
import shutil

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.io.columns import WALL_IDS
from analysis.runs.folder import FORCES_FILE, read_run
from workflow.contact import walton_braun_curve
from workflow.engine import Options, depth_steps
from workflow.engines import engine_named
from workflow.liggghts.models import liggghts_law
from workflow.runstate import RunState
from workflow.scene_file import read_scene
from workflow.stability import check_stability, stability

from tests.support.walton_braun import (
    PHASES,
    TOLERANCE,
    TRACE_EVERY,
    branches,
    gap_reloads,
    levelling_reversals,
    pair_cycle,
    plastic_overlap,
    rebounds,
    relative_errors,
    reversed_pairs,
    thermo_rows,
    traced_bed,
    wb_data,
)
from tests.support.workflow import INPUTS, assert_run_equals_generic_readers, scene_data, write_scene

WITHOUT_LIGGGHTS = "LIGGGHTS is not installed (apt-get install liggghts)"
needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None, reason=WITHOUT_LIGGGHTS)


def run_once_per_module(run, name: str):
    """A module-scoped fixture `name`: ``run(folder)`` (`walton_braun_runs`) in a fresh folder; skips without LIGGGHTS."""

    @pytest.fixture(scope="module", name=name)
    def fixture(tmp_path_factory):
        """The result of the run, computed at the first test that asks for it."""
        if shutil.which("liggghts") is None:
            pytest.skip(WITHOUT_LIGGGHTS)
        return run(tmp_path_factory.mktemp(f"wb-{name}"))

    return fixture


# -- two disks, a prescribed cycle --------------------------------------------------------------


cycle = run_once_per_module(pair_cycle, "cycle")  # sorting off throughout (no `sort_after`)


@needs_liggghts
def test_two_disk_cycle_follows_the_walton_braun_curve(cycle):
    overlaps, forces, order, law = cycle
    expected, delta_max = walton_braun_curve(overlaps, law.kn, law.unloading_stiffness)
    kind = branches(overlaps, delta_max, expected)
    errors = relative_errors(forces, expected, law.kn * np.max(overlaps))
    worst = {name: float(errors[kind == name].max()) for name in sorted(set(kind))}
    print("two-disk cycle, largest relative error per branch:", worst)
    assert {"loading", "unloading", "gap", "reloading", "continued loading", "apart"} <= set(worst)
    assert max(worst.values()) < TOLERANCE, worst
    assert order.all()  # sorting off: the pair is never stored the other way round
    gap = kind == "gap"  # force-free, overlapping, at or below the plastic overlap
    assert np.all(overlaps[gap] <= (1 - law.unloading_ratio) * delta_max[gap] * (1 + 1e-12))


@needs_liggghts
@pytest.mark.xfail(
    strict=True,
    reason="LIGGGHTS 3.8 (edinburgh/stiffness) moves delta_p down with the overlap inside the force-free gap; "
    "the textbook law keeps the old delta_p. A LIGGGHTS that changes this makes this test pass: then "
    "make the project's law (workflow.contact.walton_braun_curve) the textbook one",
)
def test_two_disk_cycle_keeps_the_textbook_plastic_overlap(cycle):
    overlaps, forces, _, law = cycle
    textbook, _ = walton_braun_curve(overlaps, law.kn, law.unloading_stiffness, follow_gap=False)
    errors = relative_errors(forces, textbook, law.kn * np.max(overlaps))
    assert errors.max() < TOLERANCE, f"{errors.max():.3g} (largest |F - F_textbook| {np.abs(forces - textbook).max():.3g} N)"


@needs_liggghts
@pytest.mark.xfail(
    strict=True,
    reason="LIGGGHTS 3.8 negates deltaMax for a pair stored the other way round (src/fix_contact_history.cpp): "
    "a spatial sort resets an unloaded contact to the loading line. A LIGGGHTS that fixes this makes this "
    "test pass: then atom sorting and several ranks can be allowed for model = walton-braun",
)
def test_sorting_keeps_the_hysteresis(tmp_path):
    overlaps, forces, order, law = pair_cycle(tmp_path, sort_after=1)  # sorted while unloaded on k2
    assert not order.all(), "the sort did not swap the pair: the test proves nothing"
    expected, _ = walton_braun_curve(overlaps, law.kn, law.unloading_stiffness)
    errors = relative_errors(forces, expected, law.kn * np.max(overlaps))
    assert errors.max() < TOLERANCE, f"{errors.max():.3g} (largest |F - F_WB| {np.abs(forces - expected).max():.3g} N)"


# -- free collisions ----------------------------------------------------------------------------


@needs_liggghts
def test_collisions_rebound_at_the_square_root_of_the_stiffness_ratio(tmp_path):
    """No dashpot: e = sqrt(k1 / k2) from the hysteresis alone, within 1% once the step resolves the contact.

    At the scene's step (Table I's dt, 1 m thickness: dt / t_c = 0.102 on
    k2 for the two smallest disks) every case but the two smallest disks
    is within 1% at every impact phase; those are within 1.5% (the branch
    changes fall between steps). At half the step every case is within 1%.
    """
    expected = math.sqrt(scene_data("punch-paper-wb")["contact"]["unloading_ratio"])
    at_scene = rebounds(tmp_path / "scene-dt")
    halved = rebounds(tmp_path / "half-dt", numerics={"timestep": 0.5 * scene_data("punch-paper-wb")["numerics"]["timestep"]})
    for label, measured in (("scene dt", at_scene), ("dt / 2", halved)):
        print(f"rebound / sqrt(k1/k2) - 1 at {label}:",
              {name: f"{(e / expected - 1).min():+.2%} to {(e / expected - 1).max():+.2%}" for name, e in measured.items()})
    for name, e in at_scene.items():
        assert e == pytest.approx(np.full(PHASES, expected), rel=0.015 if name == "two smallest disks" else 0.01), name
    for name, e in halved.items():
        assert e == pytest.approx(np.full(PHASES, expected), rel=0.01), name


# -- a bed through every phase ------------------------------------------------------------------


bed_run = run_once_per_module(traced_bed, "bed_run")


@needs_liggghts
def test_bed_reverses_no_contact_in_any_phase(bed_run):
    """Sorting off, one rank, and a levelling that parks disks instead of deleting them: no pair is ever stored
    the other way round, so every contact keeps its plastic overlap through every phase.

    ``delete_atoms`` filled each hole with the last atom and swapped the
    storage order of 5 of the 716 contacts whose disks remained (0.7%, on
    this bed before the levelling parked them), each restarting on the
    loading line. Parking moves no atom in storage; the settle after it
    starts from the restart file with the parked disks out of the neighbour
    lists, every remaining contact as it was, bit for bit.
    """
    folder, scene, law, phases = bed_run
    flips = {
        name: sum(len(reversed_pairs(a, b)) for (_, a), (_, b) in zip(frames, frames[1:]))
        for name, frames in phases.items()
    }
    (level, before), (start, after) = phases["settle_fill"][-1], phases["settle_level"][0]
    levelled, _ = levelling_reversals(folder, before)
    (step, settled), (restart_step, restarted) = phases["settle_level"][-1], phases["indent"][0]
    filled, snapshot = scene.particles.count, next(iter(read_run(folder)))[1]
    parked = set(range(1, filled + 1)) - {int(i) for i in snapshot.ids}
    kept = {key: entry for key, entry in before.items() if not set(key) & parked}
    print(f"reversed contacts: {flips} within phases; levelling {len(levelled)} of {len(kept)}; "
          f"write_restart/clear/read_restart {len(reversed_pairs(settled, restarted))}; "
          f"{len(parked)} of {filled} disks parked, {len(before) - len(kept)} contacts with them")
    assert len(parked) > 0.1 * filled and len(before) > len(kept)  # the levelling parked disks that touched the bed
    assert np.array_equal(*(np.loadtxt(folder / f"order-{name}.dump", skiprows=9) for name in ("before", "after")))
    assert flips == {"settle_fill": 0, "settle_level": 0, "indent": 0} and levelled == []
    assert start == level and after == kept  # the bed's contacts go on as they were, the parked disks' are gone
    assert restart_step == step and reversed_pairs(settled, restarted) == []
    assert all(settled[key][1] == restarted[key][1] for key in settled)  # the restart keeps every contact exactly
    assert not any(set(key) & parked for _, frame in phases["settle_level"] + phases["indent"] for key in frame)


@needs_liggghts
def test_punch_force_is_minus_its_contacts_on_the_bed(bed_run):
    """At each snapshot forces.csv's punch force is minus the punch's contact forces on the bed's disks.

    The parked disks sit above the bed, where the punch's mesh passes through them: LIGGGHTS takes a mesh
    wall's contacts from the atoms of the mesh fix's group, so the mesh is on group bed (on group all it
    pushed on parked disks that never move: 2,150 N at 10% of the 1/3-scale bed, 27 times its weight).
    """
    folder, scene, law, phases = bed_run
    rows = {int(row["step"]): row for row in csv.DictReader(open(folder / FORCES_FILE))}
    start, checked = RunState.load(folder).punch_step0, 0
    for (depth, snapshot), step in zip(read_run(folder), depth_steps(scene), strict=True):
        row = rows[start + step]
        on_disks = snapshot.wall_forces[snapshot.wall_ids == WALL_IDS["punch"]].sum(axis=0)
        logged = np.array([float(row["punch_force_x"]), float(row["punch_force_y"])])
        assert np.allclose(logged, -on_disks, rtol=1e-6, atol=1e-9), depth  # N; thermo prints 8 digits
        checked += bool(np.any(on_disks != 0))
    assert checked >= 3  # the punch touched the bed at several snapshots: the test is not empty


@needs_liggghts
def test_settled_bed_rests_on_the_walls_and_on_unloading_branches(bed_run):
    """The walls carry the weight (thermo over the settle after the levelling), every contact has unloaded.

    The instantaneous wall force swings by about 2% about the weight: on the
    unloading branch a contact is elastic (k2, no dashpot), so the bed
    rattles at the kinetic energy the settle criterion allows.
    """
    folder, scene, law, phases = bed_run
    rows = thermo_rows(folder, scene)
    first, last = phases["settle_fill"][-1][0], phases["settle_level"][-1][0]  # after the levelling's step
    carried = [sum(row[f"c_{wall}_force[2]"] for wall in ("bottom", "left", "right")) for step, row in rows.items()
               if first < step <= last]
    _, snapshot = next(read_run(folder))
    p = scene.particles
    weight = float(np.sum(p.density * p.thickness * math.pi * snapshot.radii**2) * scene.gravity)
    print(f"walls carry {np.mean(carried) / weight - 1:+.2e} of the weight on average over {len(carried)} thermo rows "
          f"(each {min(carried) / weight - 1:+.2%} to {max(carried) / weight - 1:+.2%})")
    assert np.mean(carried) == pytest.approx(weight, rel=0.01)
    contacts = [entry for entry in phases["settle_level"][-1][1].values() if entry[2] > 0]
    normal = np.array([entry[1] for entry in contacts])
    overlap = np.array([entry[2] for entry in contacts])
    unloaded = normal < law.kn * overlap * (1 - TOLERANCE)  # below the loading line: delta < delta_max
    plastic = overlap - normal / law.unloading_stiffness
    print(f"settled bed: {unloaded.sum()} of {len(contacts)} contacts on their unloading branch; F / (k1 delta) "
          f"{np.min(normal / (law.kn * overlap)):.3g} to {np.max(normal / (law.kn * overlap)):.3g}; "
          f"overlaps up to {overlap.max() / p.radius_min:.3f} r_min (median {np.median(overlap) / p.radius_min:.3f})")
    assert np.all(normal >= 0) and unloaded.mean() >= 0.99
    assert np.all(plastic > 0) and np.all(plastic <= overlap)


@needs_liggghts
def test_bed_measures_how_often_contacts_reload_from_the_gap(bed_run):
    """The share of contacts (and of the normal force) the project's gap rule touches, per phase."""
    _, _, law, phases = bed_run
    shares = {name: gap_reloads(frames, law) for name, frames in phases.items()}
    for name, share in shares.items():
        print(f"gap rule, {name}: {share}")
    assert all(0 <= share["last force share"] <= 1 for share in shares.values())
    assert shares["indent"]["fell"] > 0  # the rule is at work: the textbook law would differ there


@needs_liggghts
def test_walton_braun_snapshots_read_like_the_generic_readers(bed_run):
    folder, scene, _, _ = bed_run
    assert [depth for depth, _ in read_run(folder)] == list(scene.punch.depths)
    assert_run_equals_generic_readers(folder, scene)


# -- the guard and the refusals (no engine) -----------------------------------------------------


def with_timestep(scene, dt: float):
    """`scene` with [numerics] timestep `dt`."""
    return dataclasses.replace(scene, numerics=dataclasses.replace(scene.numerics, timestep=dt))


def test_time_step_bound_is_set_by_the_unloading_branch():
    scene = read_scene(INPUTS / "punch-paper-wb.toml")
    law = liggghts_law(scene)
    bound, reduced = scene.numerics.max_dt_ratio, 0.5 * scene.particles.mass_min
    dt = bound * math.pi * math.sqrt(reduced / law.unloading_stiffness)
    while check_ratio(with_timestep(scene, dt), law) < bound:  # the smallest refused step
        dt = math.nextafter(dt, math.inf)
    while check_ratio(with_timestep(scene, math.nextafter(dt, 0.0)), law) >= bound:
        dt = math.nextafter(dt, 0.0)
    with pytest.raises(InputError, match=r"unloading branch k2 = 10 kn") as refusal:
        check_stability(with_timestep(scene, dt), law=law)
    message = str(refusal.value)
    assert f"{dt:.4g} s is {bound:.3f} of the shortest collision time" in message and "--max-dt-ratio" in message
    report = check_stability(with_timestep(scene, math.nextafter(dt, 0.0)), law=law)
    assert report.pair < bound and "(unloading branch k2 = 10 kn)" in report.lines()[0]
    loading = dt / (math.pi * math.sqrt(reduced / law.kn))  # k1 alone would have let sqrt(10) x dt pass
    assert loading == pytest.approx(bound * math.sqrt(law.unloading_ratio))
    assert check_stability(scene, law=law).pair == pytest.approx(0.102, abs=5e-4)  # Table I's dt, 1 m thick
    thin = dataclasses.replace(scene, particles=dataclasses.replace(scene.particles, thickness=0.0254))
    assert check_ratio(thin, law) == pytest.approx(0.640, abs=5e-4)  # Table I's dt and 1 in: past Verlet's 2/pi


def check_ratio(scene, law) -> float:
    """dt / t_c of the two smallest disks under `law`, without the guard."""
    return stability(scene, law).pair


def test_stability_report_of_the_other_laws_names_no_branch():
    for name in ("punch-paper", "punch-default-matched"):
        pair, wall = check_stability(read_scene(INPUTS / f"{name}.toml")).lines()[:2]
        assert re.fullmatch(r"dt/t_c, two smallest disks:      0\.\d{3}", pair)
        assert re.fullmatch(r"dt/t_c, smallest disk on wall:  0\.\d{3}", wall)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"restitution": 0.3}, 'restitution is not a key of model = "walton-braun"'),
        ({"tangential_damping": 0.0}, 'tangential_damping is not a key of model = "walton-braun"'),
        ({"unloading_ratio": 1.0}, "unloading_ratio .* must be below 1"),
        ({"unloading_ratio": 0.0}, "unloading_ratio must be finite and > 0"),
    ],
)
def test_walton_braun_scene_refuses_keys_it_cannot_honour(tmp_path, changes, message):
    with pytest.raises(InputError, match=message):
        read_scene(write_scene(tmp_path / "s.toml", wb_data(contact=changes)))


def test_walton_braun_rolling_takes_only_friction(tmp_path):
    with pytest.raises(InputError, match='stiffness is not a key of model = "walton-braun"'):
        read_scene(write_scene(tmp_path / "s.toml", wb_data(rolling={"stiffness": 5.65})))


def test_engines_refuse_what_they_cannot_run(tmp_path):
    scene = read_scene(INPUTS / "punch-paper-wb.toml")
    with pytest.raises(InputError, match=r"no linear hysteretic normal model .* --engine liggghts$"):
        engine_named("lammps").check(scene)
    other = read_scene(write_scene(tmp_path / "kt.toml", wb_data(contact={"kt": 4.0e5})))
    with pytest.raises(InputError, match="kt must equal kn .* sets the tangential spring to kn"):
        engine_named("liggghts").check(other)
    with pytest.raises(InputError, match=r"--ranks 2: .* runs on one rank"):
        engine_named("liggghts").simulate(scene, tmp_path / "run", options=Options(ranks=2, progress=False))
    assert not (tmp_path / "run").exists()


def test_liggghts_input_of_the_walton_braun_scene():
    scene = read_scene(INPUTS / "punch-paper-wb.toml")
    script = engine_named("liggghts").input_script(scene)
    model = "model edinburgh/stiffness tangential history rolling_friction epsd2"
    settings = "fixKc on tangential_damping off limitForce on"
    assert f"pair_style gran {model} {settings}" in script
    simulations = script.count("atom_modify map array sort 0 0")  # the fill's, the settle's and the indent's
    assert simulations == 3 == script.count("clear\n") + 1
    assert script.count(f"store_force yes {settings}") == 3 * simulations  # bottom and sides
    assert f"meshes punchmesh {settings}" in script
    assert script.index("clear") < script.rindex("atom_modify map array sort 0 0")
    level = script.index("group parked variable above")  # parked, not deleted; then out of the neighbour lists
    assert "delete_atoms" not in script and script.count("neigh_modify exclude group parked all") == 2
    assert script.index("fix integrate all") < level < script.index("fix integrate bed") < script.index("fix punch bed")
    assert "write_dump all" not in script
    for line in ("coefficientRestitution peratomtypepair 2 1.0 1.0 1.0 1.0", "UnloadingStiffness peratomtypepair 2 10.0",
                 "LoadingStiffness peratomtypepair 2 525000.0", "overlapExponent scalar 1.0"):
        assert line in script
    assert "hooke" not in script.replace("# ", "")
