"""`forcechains study`: the speed study's error measures on known cases, its plan, one small real study; the scene loader."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from analysis.runs import accuracy
from analysis.snapshot import Snapshot
from workflow.scene_file import parse_scene
from workflow.stability import stability
from forcechains.study.scenes import read_scene_data
from forcechains.study.speed.plan import SpeedOptions, inertial_number, plan, scaled, skin, softened, with_dt_ratio
from forcechains.study.speed.measure import COLUMNS
from forcechains.study.speed.tables import pareto_front, publish, read_rows

from tests.support import INPUTS
from tests.support.workflow import scene_data


def _snapshot(forces: np.ndarray) -> Snapshot:
    n = len(forces) + 1
    return Snapshot(
        ids=np.arange(1, n + 1),
        positions=np.column_stack([np.arange(n, dtype=float), np.zeros(n)]),
        radii=np.full(n, 0.5),
        pairs=np.column_stack([np.arange(n - 1), np.arange(1, n)]),
        forces=forces,
    )


def test_punch_curve_error_of_known_curves():
    """Same curve: 0; a curve 3% higher everywhere: 0.03; a linear curve on another grid: 0 (interpolation exact)."""
    depth = np.linspace(0, 0.02, 41)
    force = 5.0 * depth + 0.1
    assert accuracy.punch_curve_error((depth, force), (depth, force)) == 0.0
    assert accuracy.punch_curve_error((depth, force), (depth, 1.03 * force)) == pytest.approx(0.03, rel=1e-12)
    other = np.linspace(0, 0.02, 7)
    assert accuracy.punch_curve_error((depth, force), (other, 5.0 * other + 0.1)) == pytest.approx(0.0, abs=1e-14)
    assert accuracy.punch_curve_error((depth, force), (depth + 1.0, force)) is None
    assert accuracy.punch_curve_error((depth, 0 * force), (depth, force)) is None


@given(st.lists(st.floats(0.01, 100.0), min_size=2, max_size=40), st.integers(-40, 40))
def test_contact_force_distance_ignores_the_force_scale(magnitudes, exponent):
    """|f| / <|f|> is compared: scaling every force (e.g. softer springs, same shape) changes nothing.

    The scale is a power of two so that the normalised forces are the same
    numbers exactly: a KS distance resolves any difference, rounding included.
    """
    forces = np.column_stack([np.asarray(magnitudes), np.zeros(len(magnitudes))])
    assert accuracy.contact_force_distance(_snapshot(forces), _snapshot(2.0**exponent * forces)) == 0.0


def test_contact_force_distance_of_known_distributions():
    """Equal forces (|f|/<|f|> = 1) against a spread with half its mass below 1: the CDFs differ by 1/2 at 1.

    Against a spread with a quarter below 1 (0.1, 1.2, 1.3, 1.4 over their mean 1): 3/4.
    """
    equal = np.column_stack([np.ones(4), np.zeros(4)])
    spread = np.column_stack([np.array([0.1, 0.2, 1.8, 1.9]), np.zeros(4)])
    skewed = np.column_stack([np.array([0.1, 1.2, 1.3, 1.4]), np.zeros(4)])
    assert accuracy.contact_force_distance(_snapshot(equal), _snapshot(spread)) == 0.5
    assert accuracy.contact_force_distance(_snapshot(equal), _snapshot(skewed)) == 0.75
    assert accuracy.contact_force_distance(_snapshot(0 * equal), _snapshot(spread)) is None


def _document(ids, chains, stats) -> dict:
    member = {i: k for k, chain in enumerate(chains) for i in chain}
    return {
        "stats": {"n_particles": len(ids), "n_chains": len(chains), **stats},
        "chains": chains,
        "particles": {"id": ids, "high_stress": [i in member for i in ids], "chain": [member.get(i, -1) for i in ids]},
    }


def test_chain_errors_are_relative_and_jaccard_counts_members():
    """Statistics 10% and 20% off; chain members {1,2,3} against {2,3,4}: Jaccard 2/4."""
    stats = {"fraction_high_stress": 0.5, "fraction_in_chains": 0.3, "mean_length": 4.0, "decay_length": 2.0}
    reference = _document([1, 2, 3, 4, 5], [[1, 2, 3]], stats)
    other = _document([1, 2, 3, 4, 5], [[2, 3, 4]], {**stats, "fraction_in_chains": 0.33, "mean_length": 3.2})
    errors = accuracy.chain_errors(reference, other)
    assert errors["fraction_in_chains_error"] == pytest.approx(0.1)
    assert errors["mean_length_error"] == pytest.approx(-0.2)
    assert errors["decay_length_error"] == 0.0
    assert errors["jaccard_in_chains"] == 0.5
    assert accuracy.chain_errors(reference, _document([6, 7], [], stats))["jaccard_in_chains"] is None


@given(st.lists(st.tuples(st.floats(0.1, 100), st.floats(0, 1)), min_size=1, max_size=30))
def test_pareto_front_is_the_set_nothing_beats(points):
    """No front point is beaten in both time and error by any point, and every other point is beaten by one."""
    front = pareto_front(points)
    for t, e in front:
        assert not any(u <= t and f < e or u < t and f <= e for u, f in points)
    for t, e in set(points) - set(front):
        assert any(u <= t and f <= e for u, f in front)


def test_plan_variants_change_only_what_they_say():
    """Softening keeps dt / t_c and the rolling omega dt; dt ratios hit their value; scales scale lengths and counts."""
    data = scene_data("punch-default")
    base = stability(parse_scene(data))
    soft = stability(parse_scene(softened(data, 1000.0)))
    assert soft.pair == pytest.approx(base.pair, rel=1e-12)
    assert soft.rolling == pytest.approx(base.rolling, rel=1e-12)
    assert stability(parse_scene(with_dt_ratio(data, 0.01))).worst == pytest.approx(0.01, rel=1e-12)
    half = parse_scene(scaled(data, 0.5, seed=7))
    assert half.box.width == pytest.approx(0.5 * data["box"]["width"])
    assert half.punch.width == pytest.approx(0.5 * data["punch"]["width"])
    assert half.particles.count == round(0.25 * data["particles"]["count"])
    assert half.seed == 7 and half.particles.radius_min == data["particles"]["radius_min"]


def test_plan_shares_runs_and_starts_branches_from_the_base():
    """Each distinct simulation runs once; the Table I settings are the base scene itself, shortened."""
    data = scene_data("punch-default")
    study = plan(data, SpeedOptions())
    runs = study.runs()
    assert runs[0] is study.base and len({r.folder for r in runs}) == len(runs)
    assert study.base.data["punch"]["depths"] == [0.0, 0.01, 0.02]
    table = [s for s in study.settings if "Table I" in s.label]
    assert {s.runs[0].folder for s in table} == {"base", "table-i-indent", "table-i-settle"}  # base: prep's reference
    assert all(s.runs[0].data == study.base.data for s in table)
    for setting in study.settings:
        assert all(run.branch in (None, "settle_fill", "settle_level") for run in setting.runs)
        if setting.sweep == "dt" and "forced" not in setting.label:
            assert stability(parse_scene(setting.runs[0].data)).worst == pytest.approx(setting.value, rel=1e-9)
    refs = {s.sweep: s.reference[0].folder for s in study.settings if s.sweep in ("dt", "stiffness", "snapshots")}
    assert refs == {"dt": "dt-0.0100", "stiffness": "table-i-settle", "snapshots": "table-i-indent"}


def test_lever_sweeps_change_one_thing_each():
    """prep runs fresh beds against the base run; punch and neighbor branch the same settled bed.

    Each variant differs from the shortened base scene in the one key its
    label names, by the factor it names; the inertial number grows with the
    punch speed, I = (v / H) d sqrt(2 / (g H)) for p = rho g H / 2.
    """
    data = scene_data("punch-default")
    study = plan(data, SpeedOptions(sweeps=("prep", "punch", "neighbor")))
    base = study.base.data

    def changes(variant: dict) -> dict:
        return {(t, k): v for t in variant for k, v in variant[t].items() if base.get(t, {}).get(k) != v}

    found = {(s.sweep, s.value): (s.runs[0], s.reference[0]) for s in study.settings}
    assert changes(found["prep", 1.0][0].data) == {("fill", "friction"): 0.0}
    assert changes(found["prep", 2.0][0].data) == {("settle", "mean_ke"): pytest.approx(1e-8)}
    assert changes(found["prep", 4.0][0].data) == {("numerics", "timestep"): 0.5 * base["numerics"]["timestep"]}
    assert all(run.branch is None and ref is study.base for (sweep, _), (run, ref) in found.items() if sweep == "prep")
    for factor in (2.0, 4.0, 8.0):
        run, ref = found["punch", factor]
        assert changes(run.data) == {("punch", "velocity"): factor * base["punch"]["velocity"]}
        assert run.branch == "settle_level" and ref.folder == "table-i-indent"
        assert inertial_number(run.data) == pytest.approx(factor * inertial_number(base), rel=1e-12)
    run, _ = found["neighbor", 5.0]
    assert changes(run.data) == {("numerics", "skin"): pytest.approx(5 * 0.2 * base["particles"]["radius_min"])}
    assert skin(run.data) == pytest.approx(5 * skin(base))
    scene = parse_scene(base)
    diameter = scene.particles.radius_min + scene.particles.radius_max
    height = scene.box.bed_height
    expected = scene.punch.velocity / height * diameter * math.sqrt(2.0 / (scene.gravity * height))
    assert inertial_number(base) == pytest.approx(expected, rel=1e-12)


def test_neighbour_cadence_and_engine_sweeps_change_one_thing_each():
    """checks, bins and cadence branch the base run's settled bed and change one [numerics] or [punch] key;
    engine runs LIGGGHTS and LAMMPS on the same matched scene from the fill, LAMMPS the reference."""
    data = scene_data("punch-default")
    study = plan(data, SpeedOptions(sweeps=("checks", "bins", "cadence", "engine")))
    base = study.base.data

    def changes(variant: dict) -> dict:
        keys = {(t, k) for t in (*variant, *base) for k in (*variant.get(t, {}), *base.get(t, {}))}
        return {(t, k): variant.get(t, {}).get(k) for t, k in keys if base.get(t, {}).get(k) != variant.get(t, {}).get(k)}

    found = {(s.sweep, s.value): (s.runs[0], s.reference[0]) for s in study.settings}
    assert changes(found["checks", 5.0][0].data) == {("numerics", "neigh_every"): 5}
    assert changes(found["cadence", 20.0][0].data) == {("punch", "log_every"): 20}
    assert changes(found["cadence", 5.0][0].data) == {("numerics", "restart_every"): 5.0}
    scene = parse_scene(base)
    lammps_bins = 0.5 * (2 * scene.particles.radius_max + scene.numerics.skin)  # LAMMPS: half the cutoff
    assert changes(found["bins", 2.0][0].data) == {("numerics", "binsize"): pytest.approx(2 * lammps_bins)}
    for (sweep, _), (run, ref) in found.items():
        if sweep != "engine":
            assert run.branch in ("settle_level", None) and ref.folder == "table-i-indent"
            assert run.branch == "settle_level" or run is ref
    liggghts, lammps = found["engine", 1.0]
    assert (liggghts.engine, lammps.engine, liggghts.branch, lammps.branch) == ("liggghts", "lammps", None, None)
    assert liggghts.data == lammps.data and liggghts.data["contact"]["model"] == "matched"
    assert changes(lammps.data).keys() <= {("contact", k) for k in ("model", "tangential_damping", "restitution")} | {
        ("rolling", "stiffness"), ("rolling", "damping")}


def test_a_study_of_some_sweeps_adds_to_the_folders_earlier_one(tmp_path):
    """Rows of sweeps not run are kept from OUT/study.csv, number for number; the sweeps run replace theirs."""
    def row(sweep: str, setting: str, value: float, seconds: float) -> dict:
        return dict.fromkeys(COLUMNS) | {"sweep": sweep, "setting": setting, "value": value, "status": "done",
                                         "disks": 4044, "indent_seconds": seconds, "wall_seconds": seconds,
                                         "punch_force_error": 0.1, "message": ""}

    earlier = [row("dt", "dt/t_c = 0.01", 0.01, 498.0050176699988), row("punch", "speed x2", 2.0, 1.0)]
    publish(tmp_path, earlier, INPUTS / "punch-default.toml", "first", 1.0, 1)
    publish(tmp_path, [row("punch", "speed x4", 4.0, 2.0)], INPUTS / "punch-default.toml", "second", 1.0, 1)
    rows = read_rows(tmp_path / "study.csv")
    assert [(r["sweep"], r["setting"]) for r in rows] == [("dt", "dt/t_c = 0.01"), ("punch", "speed x4")]
    assert rows[0]["indent_seconds"] == 498.0050176699988 and rows[0]["disks"] == 4044
    assert "The rows of dt are kept from the earlier `study.csv`" in (tmp_path / "study.md").read_text()


@pytest.mark.engine("lammps")
def test_study_of_the_tiny_scene_writes_its_tables(tmp_path, capsys):
    """A small real study (tiny scene, two dt settings, a forced one, two alphas): files, rows and refusal.

    The reference row has zero error and Jaccard 1 by construction; the
    forced run is refused by the rolling-spring guard and says so.
    """
    pytest.importorskip("lammps")
    from forcechains import cli

    out = tmp_path / "out"
    status = cli.main([
        "study", str(INPUTS / "punch-tiny.toml"), "--work", str(tmp_path / "work"), "--out", str(out),
        "--workers", "2", "--sweeps", "dt,alpha", "--dt-ratios", "0.1", "--alphas", "30,45", "--final-depth", "0.01",
    ])
    assert status == 0
    rows = list(csv.DictReader(open(out / "study.csv")))
    by_setting = {row["setting"]: row for row in rows}
    reference = by_setting["dt/t_c = 0.1"]
    assert float(reference["punch_force_error"]) == 0.0 and float(reference["jaccard_in_chains"]) == 1.0
    table = by_setting["dt/t_c = 0.179 (Table I)"]
    assert table["status"] == "done" and 0 < float(table["atom_steps_per_second"])
    assert math.isfinite(float(table["punch_force_error"]))
    forced = by_setting["dt/t_c = 0.25 (forced past the guard)"]
    assert forced["status"] == "refused" and "Verlet" in forced["message"]
    assert float(by_setting["alpha = 45 deg"]["fraction_in_chains_error"]) == 0.0
    assert (out / "pareto.png").stat().st_size > 0
    assert "Time step" in (out / "study.md").read_text()
    assert "dt-0.2500-forced: refused" in capsys.readouterr().err


@pytest.mark.parametrize("plan_name", ["speed", "factors", "spacing"])
def test_every_plan_reads_its_scene_with_one_loader_and_one_error_style(tmp_path, capsys, plan_name):
    """A missing or broken scene file: one line, the same for every plan, exit status 2, nothing run."""
    from forcechains import cli

    broken = tmp_path / "broken.toml"
    broken.write_text("[scene\nname = 1\n")
    for scene, message in ((tmp_path / "missing.toml", "no such scene file"), (broken, "not valid TOML: ")):
        status = cli.main(["study", str(scene), "--plan", plan_name, "--work", str(tmp_path / "work"),
                           "--out", str(tmp_path / "out")])
        err = capsys.readouterr().err
        assert status == 2 and err.startswith(f"forcechains study: error: {scene}: {message}") and err.count("\n") == 1
    assert not (tmp_path / "work").exists() and not (tmp_path / "out").exists()
    assert read_scene_data(INPUTS / "punch-tiny.toml")["scene"]["name"] == "punch-tiny"
