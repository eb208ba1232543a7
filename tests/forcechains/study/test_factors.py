"""The factor study (forcechains.study.factors): its plan, the LAMMPS-only preparation settings, its measurements and a tiny real study."""

from __future__ import annotations

import copy
import csv
import math
from dataclasses import replace

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.errors import InputError
from analysis.snapshot import Snapshot
from forcechains.study.factors.measure import _crossing, alignment, bed, under_punch_column
from forcechains.study.factors.plan import ROLLING_DT_DIVISOR, WB_DT_DIVISOR, FactorOptions, plan
from forcechains.study.factors.tables import differs, summarise
from workflow.engines import engine_named
from workflow.scene_file import parse_scene
from workflow.stability import stability

from tests.support.workflow import scene_data, variant


def test_every_factor_changes_one_thing_and_passes_its_engines_guards():
    """Each factor's runs differ from the same-seed base run only in what the factor says (and depths, dt)."""
    data = scene_data("punch-default")
    factors = {factor.name: factor for factor in plan(data).factors}
    base = factors["base"].runs[0].data
    assert base["punch"]["depths"][-1] == pytest.approx(0.20) and len(base["punch"]["depths"]) == 21
    dt = data["numerics"]["timestep"]
    expected = {
        "thickness-1m": ("particles", "thickness", 1.0, dt),
        "rotational-222": ("rolling", "stiffness", 222.0, dt / ROLLING_DT_DIVISOR),
        "friction-0.3": ("contact", "friction", 0.3, dt / 2),
        "friction-0.5": ("contact", "friction", 0.5, dt / 2),
        "pour-frictionless": ("fill", "friction", 0.0, dt),
        "settle-damped": ("settle", "damping", FactorOptions().settle_damping, dt),
    }
    for name, (table, key, value, timestep) in expected.items():
        run = factors[name].runs[0]
        assert run.data[table][key] == value and run.data["numerics"]["timestep"] == pytest.approx(timestep)
        reverted = copy.deepcopy(run.data)
        reverted[table][key] = base[table].get(key) if key in base.get(table, {}) else None
        if reverted[table][key] is None:
            del reverted[table][key]
        reverted["numerics"]["timestep"] = dt
        reverted["punch"]["depths"] = base["punch"]["depths"]
        assert reverted == base, name
    assert "rolling" not in factors["no-rolling"].runs[0].data
    wb = factors["walton-braun"].runs[0]
    assert wb.engine == "liggghts" and wb.data["contact"]["model"] == "walton-braun"
    assert wb.data["numerics"]["timestep"] == pytest.approx(dt / WB_DT_DIVISOR)
    for factor in factors.values():
        for run in factor.runs:
            engine_named(run.engine).check(parse_scene(copy.deepcopy(run.data)))  # no guard refuses


def test_walton_braun_factor_takes_its_time_step_divisor():
    """``--wb-dt-divisor 7``: dt / 7 on the unloading branch's guard (dt/t_c 0.09 at 1 in), named in the label."""
    data = scene_data("punch-default")
    (wb,) = [f for f in plan(data, FactorOptions(factors=("walton-braun",), wb_dt_divisor=7.0)).factors
             if f.name == "walton-braun"]
    assert all(run.data["numerics"]["timestep"] == pytest.approx(data["numerics"]["timestep"] / 7) for run in wb.runs)
    assert wb.label.endswith("(dt / 7)")
    assert stability(parse_scene(copy.deepcopy(wb.runs[0].data))).worst == pytest.approx(0.0914, abs=5e-4)


def test_branches_start_from_their_seeds_base_and_first_seeds_run_first():
    study = plan(scene_data("punch-default"))
    factors, runs = study.factors, study.runs()
    assert [run.folder for run in runs[:3]] == ["base-seed-1", "base-seed-2", "base-seed-3"]
    for run in runs:
        seed = run.data["scene"]["seed"]
        assert run.rank == seed - 1
        if run.branch is not None:
            assert run.branch == "settle_fill" and run.parent == f"base-seed-{seed}"
    fresh = {f.name for f in factors if f.runs[0].branch is None}
    assert fresh == {"base", "liggghts-matched", "walton-braun", "thickness-1m", "pour-frictionless", "settle-damped"}
    assert len({run.folder for run in runs}) == len(runs) == 3 * 10 - 2  # rotational-222: one seed


def test_plan_refuses_what_it_cannot_vary():
    data = scene_data("punch-default")
    with pytest.raises(InputError, match="unknown factor"):
        plan(data, FactorOptions(factors=("gravity",)))
    matched = scene_data("punch-default-matched")
    with pytest.raises(InputError, match="LAMMPS route"):
        plan(matched)
    no_punch = copy.deepcopy(data)
    del no_punch["punch"]
    with pytest.raises(InputError, match=r"\[punch\]"):
        plan(no_punch)


def test_preparation_settings_are_read_checked_and_lammps_only(tmp_path):
    scene = parse_scene(copy.deepcopy({**scene_data(), "fill": {"friction": 0.0}, "settle": {
        **scene_data()["settle"], "damping": 0.02}}))
    assert scene.fill.friction == 0.0 and scene.settle.damping == 0.02
    default = parse_scene(scene_data())
    assert default.fill.friction is None and default.settle.damping == 0.0
    for table, key in (("fill", "friction"), ("settle", "damping")):
        bad = scene_data()
        bad.setdefault(table, {})[key] = -0.1
        with pytest.raises(InputError, match=f"{key} must be finite and >= 0"):
            parse_scene(bad)
    matched = scene_data("punch-default-matched")
    matched["settle"]["damping"] = 0.02
    with pytest.raises(InputError, match=r"\[settle\] damping run in LAMMPS only"):
        engine_named("liggghts").law(parse_scene(matched))


def test_lammps_input_holds_the_preparation_settings_in_the_settle_phases_only():
    lammps = engine_named("lammps")
    scene = parse_scene({**scene_data(), "fill": {"friction": 0.0}, "settle": {**scene_data()["settle"], "damping": 0.02}})
    script = lammps.input_script(scene).splitlines()
    viscous = [k for k, line in enumerate(script) if line.startswith("fix settle_damping all viscous 0.02")]
    unfix = [k for k, line in enumerate(script) if line == "unfix settle_damping"]
    assert len(viscous) == len(unfix) == 2 and all(a < b for a, b in zip(viscous, unfix))
    strings = {line.split()[1]: line.split()[3] for line in script if line.startswith("variable") and " string " in line}
    pair_coeffs = [(k, strings[line.split()[-1].strip("${}")]) for k, line in enumerate(script)
                   if line.startswith("pair_coeff")]  # the friction is the last word: a string variable
    assert [mu for _, mu in pair_coeffs] == ["0.1", "0.0", "0.1"]  # the scene's, the pour's, the scene's again
    level = next(k for k, line in enumerate(script) if line.startswith("delete_atoms"))
    assert viscous[0] < pair_coeffs[2][0] < level  # ... before the levelling
    plain = lammps.input_script(parse_scene(scene_data()))
    assert "viscous" not in plain and plain.count("pair_coeff") == 1


def _line_of_disks(n: int, direction: np.ndarray) -> Snapshot:
    """n unit-spaced disks along `direction`, each in contact with the next, pushed together end to end."""
    positions = np.outer(np.arange(n, dtype=float), direction) + 5.0
    pairs = np.array([[k, k + 1] for k in range(n - 1)])
    forces = np.repeat(-direction[None, :], n - 1, axis=0)  # force on the first of each pair: compressive
    return Snapshot(ids=np.arange(1, n + 1), positions=positions, radii=np.full(n, 0.5), pairs=pairs,
                    forces=forces).validate()


def test_alignment_of_a_straight_loaded_line_is_perfect():
    """Along a line of disks loaded end to end, sigma3 lies on the line: |cos| = 1, no spread, tilt known."""
    direction = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    snapshot = _line_of_disks(6, direction)
    found = find_force_chains(snapshot)
    result = replace(found, high_stress=np.ones_like(found.high_stress))  # every disk, for the measure alone
    measured = alignment(snapshot, result)
    assert measured["mean_abs_cos"] == pytest.approx(1.0) and measured["within_45"] == 1.0
    assert measured["direction_spread_deg"] == pytest.approx(0.0, abs=1e-6)
    assert measured["tilt_deg"] == pytest.approx(60.0)
    assert measured["deviator_ratio"] == pytest.approx(1.0)  # uniaxial: sigma1 = 0
    assert measured["lateral_ratio"] == pytest.approx(3.0)  # sigma ~ d d: cos^2 30 / sin^2 30


def test_packing_fraction_coordination_and_column_of_a_known_bed():
    snapshot = _line_of_disks(4, np.array([1.0, 0.0]))
    scene = {"box": {"width": 14.0, "bed_height": 2.0}, "punch": {"width": 1.0}}
    measured = bed(snapshot, scene)
    assert measured["packing_fraction"] == pytest.approx(4 * math.pi * 0.25 / 28.0)
    assert measured["coordination"] == pytest.approx(2 * 3 / 4)
    assert under_punch_column(snapshot, scene).tolist() == [False, True, True, True]  # x = 5..8, column 5.5-8.5
    scene["punch"]["width"] = 0.5  # column 6.25-7.75
    assert under_punch_column(snapshot, scene).tolist() == [False, False, True, False]


def test_crossing_interpolates_where_a_rising_statistic_passes_the_value():
    alphas = np.array([20.0, 25.0, 30.0])
    assert _crossing(alphas, np.array([0.3, 0.4, 0.6]), 0.5) == pytest.approx(27.5)
    assert _crossing(alphas, np.array([0.3, 0.4, 0.45]), 0.5) is None
    assert _crossing(alphas, np.array([0.6, 0.7, 0.8]), 0.5) is None  # already above at the smallest alpha


def test_seed_means_spreads_changes_and_the_difference_rule():
    runs = {
        "base": [{"label": "b", "chains_bed_0": 10.0, "chains_bed_10": 8.0},
                 {"label": "b", "chains_bed_0": 12.0, "chains_bed_10": 12.0}],
        "wide": [{"label": "w", "chains_bed_0": 30.0, "chains_bed_10": 31.0}],
    }
    base, wide = summarise(runs)
    assert base["chains_bed_0"] == 11.0 and base["chains_bed_0_spread"] == pytest.approx(math.sqrt(2))
    assert base["chains_bed_change_0_10"] == -1.0 and base["seeds"] == 2
    assert wide["chains_bed_0_spread"] is None and wide["chains_bed_change_0_10"] == 1.0
    assert differs(wide, base, "chains_bed_0")  # 19 > sqrt(2 + 2)
    assert not differs(base, base, "chains_bed_0")
    close = summarise({"c": [{"label": "c", "chains_bed_0": 12.0}]})[0]
    assert not differs(close, base, "chains_bed_0")  # 1 < 2


@pytest.mark.engine("lammps")
def test_a_tiny_factor_study_runs_measures_and_publishes(tmp_path, capsys):
    """The tiny scene, one seed, the base and one branched factor: every file, one row a factor."""
    from forcechains import cli

    scene = variant(tmp_path / "tiny.toml", punch={"depths": [0.0, 0.01, 0.02]}, settle={"max_time": 0.3})
    out = tmp_path / "out"
    status = cli.main(["study", str(scene), "--plan", "factors", "--factors", "no-rolling", "--seeds", "1",
                       "--work", str(tmp_path / "work"), "--out", str(out), "--workers", "2"])
    assert status == 0, capsys.readouterr().err
    rows = list(csv.DictReader(open(out / "factors.csv")))
    assert [row["factor"] for row in rows] == ["base", "no-rolling"]
    assert all(0 < float(row["packing_fraction"]) < 1 for row in rows)
    runs = list(csv.DictReader(open(out / "runs.csv")))
    assert [row["folder"] for row in runs] == ["base-seed-1", "no-rolling-seed-1"]
    assert (out / "shifts.png").stat().st_size > 0 and "Section VI, whole bed" in (out / "factors.md").read_text()
    assert (tmp_path / "work" / "base-seed-1.measured.json").exists()
