"""
Cross-validate your own DEM code
================================

Does a DEM code of your own compute the forces LAMMPS computes, and does it
give the same force chains? This tutorial takes beds from a LAMMPS run
(`forcechains export`), computes their contact forces with a small "in-house
code" written here in NumPy for the same documented contact law, writes them
in the CSV interchange as a foreign run folder, and compares them with LAMMPS'
contact by contact (`forcechains.same_state.pair_differences` and
`wall_differences`) and chain by chain (`forcechains compare`). The guide
``docs/guide/cross-validate.md`` has the whole procedure.

SI units (m, kg, s, N, Pa), tension positive.
"""

# %%
# A law both codes express exactly
# --------------------------------
# The scene ``inputs/punch-tiny-three.toml`` (about 350 disks, Table I's
# springs) runs ``[contact] model = "viscoelastic"``, the law this project
# wrote so that LAMMPS, LIGGGHTS and YADE express it with the same numbers:
#
# * normal: ``F_n = max(0, kn delta + c_n v)``, with ``delta`` the overlap,
#   ``v`` the approach speed along the line of centres and ``c_n`` (N s/m) the
#   same for every contact; never pulling;
# * tangential: a spring ``kt`` on the accumulated tangential displacement,
#   capped at ``friction x F_n``, no dashpot; no rolling resistance.
#
# We simulate a copy shortened to three snapshots (0, 1% and 2% of the bed
# height), about 10 s on one core, and analyse it.

import json
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import analysis
import forcechains
from analysis.io.csvfile import write_csv
from forcechains.figures import plot_chains
from forcechains.same_state import pair_differences, wall_differences

here = Path.cwd()  # the repository, or docs/tutorials when the site's build runs this
ROOT = next((p for p in (here, *here.parents) if (p / "inputs").is_dir()), None)
if ROOT is None:
    raise SystemExit(f"run this from inside the forcechains repository, not {here}")


def run_forcechains(*arguments: str) -> subprocess.CompletedProcess:
    """``forcechains ARGUMENTS`` with the forcechains imported here; an error if it fails."""
    environment = dict(os.environ, PYTHONPATH=str(Path(forcechains.__file__).resolve().parents[1]))
    done = subprocess.run([sys.executable, "-m", "forcechains", *arguments],
                          capture_output=True, text=True, env=environment)
    if done.returncode != 0:
        raise RuntimeError(f"forcechains {' '.join(arguments)}: exit status {done.returncode}\n"
                           f"{done.stdout}{done.stderr}")
    return done


work = tempfile.TemporaryDirectory()  # everything this tutorial writes goes here
folder = Path(work.name)
DEPTHS = (0.0, 0.01, 0.02)
scene_text = (ROOT / "inputs" / "punch-tiny-three.toml").read_text()
depth_line = next(line for line in scene_text.splitlines() if line.startswith("depths ="))
scene = folder / "punch-tiny-three-short.toml"
scene.write_text(scene_text.replace(depth_line, f"depths = {list(DEPTHS)}"))
assert tomllib.loads(scene.read_text())["punch"]["depths"] == list(DEPTHS)

ours = folder / "lammps"
print(run_forcechains("simulate", str(scene), "--out", str(ours)).stderr.splitlines()[-1])
print(run_forcechains("analyze", str(ours)).stdout)

# %%
# The bed for your code
# ---------------------
# ``forcechains export RUN --depth D --out DIR`` writes the state at one
# snapshot in a neutral form: ``particles.csv`` (``id,x,y,radius,mass,
# inertia,vx,vy,omegaz``), ``contacts.csv`` (LAMMPS' forces in the
# interchange, plus the overlap) and ``bed.json`` (units, conventions, the
# walls, the punch, gravity, the law's numbers).

for depth in DEPTHS:
    run_forcechains("export", str(ours), "--depth", str(depth),
                    "--out", str(folder / f"bed-{depth:.4f}"))
bed = json.loads((folder / "bed-0.0200" / "bed.json").read_text())
print(json.dumps({key: bed[key] for key in ("walls", "punch", "contact")}, indent=1))

# %%
# The in-house code
# -----------------
# This is the part that stands for your code: from the exported positions,
# radii and velocities it finds every touching pair and every disk touching a
# wall, and applies the normal law above. The bottom (wall -1) is the line
# y = 0, the side walls (-2) x = 0 and x = width, the punch (-3) a box moving
# down at its velocity, so its closest point to a disk may be on its face or
# on a corner. A contact's point is on the line of centres at ``r_i - delta/2``
# from the centre of ``i`` (on the wall's surface for a wall).
#
# One thing it cannot do from these files, as no engine dumps it: the
# tangential springs (their accumulated displacement), so its tangential
# forces are zero. ``bed.json``'s ``face_y`` is the punch's face at the
# snapshot's time step (a depth is reached at the nearest whole step, up to
# ``v dt / 2`` from the depth's exact height: as much as a punch contact's
# overlap), so the code takes it as it is.


def in_house_forces(bed_folder: Path) -> analysis.Snapshot:
    """The exported bed in `bed_folder` with its viscoelastic normal forces, as a Snapshot."""
    bed = json.loads((bed_folder / "bed.json").read_text())
    table = np.genfromtxt(bed_folder / "particles.csv", delimiter=",", names=True)
    ids = table["id"].astype(np.int64)
    x = np.column_stack([table["x"], table["y"]])
    v = np.column_stack([table["vx"], table["vy"]])
    r = table["radius"]
    kn, cn = bed["contact"]["kn"], bed["contact"]["damping"]

    def normal_force(overlap, unit, relative_velocity):
        """max(0, kn delta + c_n v) on the disk, `unit` pointing from it to what it touches."""
        approach = np.einsum("kd,kd->k", relative_velocity, unit)
        return -np.maximum(0.0, kn * overlap + cn * approach)[:, None] * unit

    i, j = np.triu_indices(len(r), 1)
    branch = x[j] - x[i]
    distance = np.hypot(branch[:, 0], branch[:, 1])
    touching = distance < r[i] + r[j]
    i, j, branch, distance = i[touching], j[touching], branch[touching], distance[touching]
    unit = branch / distance[:, None]
    overlap = r[i] + r[j] - distance
    pair_forces = normal_force(overlap, unit, v[i] - v[j])
    pair_points = x[i] + (r[i] - overlap / 2)[:, None] * unit

    width, punch = bed["box"]["width"], bed["punch"]
    face = punch["face_y"]
    lower = np.array([punch["x"][0], face])
    upper = np.array([punch["x"][1], face + punch["height"]])
    walls = [  # (wall id, the wall's closest point to each centre, the wall's velocity)
        (-1, np.column_stack([x[:, 0], np.zeros(len(r))]), (0.0, 0.0)),
        (-2, np.column_stack([np.zeros(len(r)), x[:, 1]]), (0.0, 0.0)),
        (-2, np.column_stack([np.full(len(r), width), x[:, 1]]), (0.0, 0.0)),
        (-3, np.clip(x, lower, upper), (0.0, -punch["velocity"])),
    ]
    rows, wall_ids, wall_forces, wall_points = [], [], [], []
    for wall, closest, velocity in walls:
        gap = closest - x
        distance = np.hypot(gap[:, 0], gap[:, 1])
        k = np.flatnonzero(distance < r)
        unit = gap[k] / distance[k, None]
        rows.append(k)
        wall_ids.append(np.full(k.size, wall))
        wall_forces.append(normal_force(r[k] - distance[k], unit, v[k] - np.asarray(velocity)))
        wall_points.append(closest[k])
    return analysis.Snapshot(
        ids=ids, positions=x, radii=r, pairs=np.column_stack([i, j]), forces=pair_forces,
        contact_points=pair_points,
        wall_particles=np.concatenate(rows), wall_ids=np.concatenate(wall_ids),
        wall_forces=np.concatenate(wall_forces), wall_points=np.concatenate(wall_points),
    ).validate()


# %%
# Its run as a foreign run folder
# -------------------------------
# Another code's run comes in as a folder with ``run.toml`` (``thickness`` in
# m is required; ``bed_height``, ``box``, ``punch_width``, ``engine``,
# ``name`` optional) and per depth ``depth-D.particles.csv`` and
# ``depth-D.contacts.csv`` (the interchange: the force on ``i`` due to ``j``,
# negative ``j`` a wall with its contact point), D with 4 decimals.
# `analysis.io.csvfile.write_csv` writes a `Snapshot` in that form, every
# float with 17 significant digits.

theirs = folder / "in-house"
theirs.mkdir()
(theirs / "run.toml").write_text(
    f'thickness = {bed["particles"]["thickness"]}\nbed_height = {bed["box"]["bed_height"]}\n'
    f'box = [0.0, {bed["box"]["width"]}, 0.0, {bed["box"]["fill_height"]}]\n'
    f'punch_width = {bed["punch"]["x"][1] - bed["punch"]["x"][0]:.6g}\n'
    'engine = "in-house NumPy"\nname = "in-house"\n')
for depth in DEPTHS:
    snapshot = in_house_forces(folder / f"bed-{depth:.4f}")
    name = f"depth-{depth:.4f}"
    write_csv(snapshot, theirs / f"{name}.particles.csv", theirs / f"{name}.contacts.csv")
print((theirs / "run.toml").read_text())
print(*(theirs / "depth-0.0200.contacts.csv").read_text().splitlines()[:3], sep="\n")

# %%
# Same state, same forces
# -----------------------
# Both folders read the same way: `forcechains.Run` (or `analysis.read_run`).
# `pair_differences` keys the contacts by their two ids and reports the pairs
# only one code has, and the largest difference of each contact's force along
# the line of centres (normal) and across it (tangential), relative to
# LAMMPS' force on that contact; `wall_differences` the same for the walls.

lammps_run, inhouse_run = forcechains.Run(ours), forcechains.Run(theirs)
assert lammps_run.depths == inhouse_run.depths == list(DEPTHS)
print("depth  pairs (LAMMPS, ours)  only in one  normal   tangential  walls (LAMMPS, ours)  wall")
for depth in DEPTHS:
    reference, other = lammps_run.snapshots[depth], inhouse_run.snapshots[depth]
    pairs, walls = pair_differences(reference, other), wall_differences(reference, other)
    only = len(pairs["only_in_first"]) + len(pairs["only_in_other"])
    only += len(walls["walls_only_in_first"]) + len(walls["walls_only_in_other"])
    print(f"{100 * depth:4.0f}%  {str(pairs['n_pairs']):>20}  {only:11d}  "
          f"{pairs['max_rel_normal']:.1e}  {pairs['max_rel_tangential']:.4f}      "
          f"{str(walls['n_walls']):>18}  {walls['max_rel_wall']:.4f}")
    assert only == 0 and pairs["max_rel_normal"] < 1e-8
    cap = 0.1 / np.sqrt(1 + 0.1**2)  # the largest share of |F| a tangential part F_t <= 0.1 F_n has
    assert max(pairs["max_rel_tangential"], walls["max_rel_wall"]) < cap + 1e-9

# %%
# Every contact is found by both codes, and the normal forces agree to
# round-off. The relative differences above are largest on the weakest
# contacts; in newtons (below) the largest is about ``kn`` times the rounding
# of an overlap computed from coordinates near 0.05 m (one unit in the last
# place of 0.05 is 7e-18 m; times ``kn = 5.25e5`` N/m, 4e-12 N). The
# tangential and wall columns are what the in-house code leaves out, the
# tangential springs: relative to the whole force, a tangential part
# ``F_t <= mu F_n`` is at most ``mu / sqrt(1 + mu^2) = 0.0995`` for
# ``mu = 0.1``, which is the largest difference found: those contacts slide,
# at the Coulomb cap.

reference, other = lammps_run.snapshots[0.02], inhouse_run.snapshots[0.02]
key = {tuple(sorted(pair)): k for k, pair in enumerate(reference.ids[reference.pairs].tolist())}
rows = np.array([key[tuple(sorted(pair))] for pair in other.ids[other.pairs].tolist()])
unit = reference.positions[reference.pairs[rows, 1]] - reference.positions[reference.pairs[rows, 0]]
unit /= np.linalg.norm(unit, axis=1)[:, None]
sign = np.where(reference.ids[reference.pairs[rows, 0]] == other.ids[other.pairs[:, 0]], 1.0, -1.0)
force = reference.forces[rows]
lammps_normal = -np.einsum("kd,kd->k", force, unit)  # the compressive normal force, N
lammps_tangential = np.abs(force[:, 0] * unit[:, 1] - force[:, 1] * unit[:, 0])
ours_normal = -sign * np.einsum("kd,kd->k", other.forces, unit)
difference = np.abs(ours_normal - lammps_normal)
print(f"normal forces: largest |difference| {difference.max():.1e} N, median relative difference "
      f"{np.median(difference / lammps_normal):.1e} (mean {lammps_normal.mean():.3f} N)")
assert difference.max() < 1e-10
ratio = lammps_tangential / lammps_normal
print(f"LAMMPS' tangential / normal force: median {np.median(ratio):.3f}; "
      f"at the cap mu = 0.1: {np.mean(ratio > 0.0999):.2f} of the contacts")

fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
left.loglog(lammps_normal, ours_normal, ".", markersize=3)
span = [lammps_normal.min(), lammps_normal.max()]
left.plot(span, span, "k-", linewidth=0.5)
left.set_xlabel("LAMMPS normal force (N)")
left.set_ylabel("in-house normal force (N)")
left.set_title("Normal forces at 2% depth, contact by contact")
right.hist(ratio, bins=40)
right.axvline(0.1, color="k", linewidth=0.8, linestyle="--")
right.set_xlabel("LAMMPS tangential / normal force (dashed: friction 0.1)")
right.set_ylabel("contacts")
right.set_title("What the in-house code leaves out")
plt.show()

# %%
# Same chains?
# ------------
# The foreign folder is analysed and compared like a run of ours:
# ``forcechains analyze THEIRS``, then ``forcechains compare RUN THEIRS``,
# which matches the depths and writes the statistics side by side, a
# two-sample test of the chain lengths and, since the particle ids match, the
# Jaccard index of the strong networks and of chain membership (1: the same
# disks).

print(run_forcechains("analyze", str(theirs)).stdout)
run_forcechains("compare", str(ours), str(theirs), "--out", str(folder / "compare.md"),
                "--json", str(folder / "compare.json"))
comparison = json.loads((folder / "compare.json").read_text())
print("depth   in chains (LAMMPS, ours)  mean length (LAMMPS, ours)  Jaccard: strong, chains")
for label, pair in comparison["pairs"].items():
    a, b = pair["a"], pair["b"]
    print(f"{label:>6}  {a['fraction_in_chains']:.3f}, {b['fraction_in_chains']:.3f}"
          f"              {a['mean_length']:.2f}, {b['mean_length']:.2f}"
          f"                  {pair['jaccard_high_stress']:.3f}, {pair['jaccard_in_chains']:.3f}")
print(sorted(p.name for p in folder.glob("compare.*")))

# %%
# ``compare.md`` holds the whole table, ``compare.png`` its figure:

image = plt.imread(folder / "compare.png")
fig, ax = plt.subplots(figsize=(12, 12 * image.shape[0] / image.shape[1]), constrained_layout=True)
ax.imshow(image)
ax.set_axis_off()
plt.show()

# %%
# The two force sets differ only by LAMMPS' tangential forces, and those move
# a few disks: a disk's ``|sigma3|`` (eqs. 1-3) crosses the eq. (5) mean, or
# its sigma3 axis turns across the 45-degree limit of eqs. (6)-(7), and a link
# is made or broken. The chains of both at 2% depth:

fig, axes = plt.subplots(2, 1, figsize=(9, 8), constrained_layout=True)
for ax, (name, run) in zip(axes, (("LAMMPS", lammps_run), ("in-house (normal forces)", inhouse_run))):
    snapshot = run.snapshots[0.02]
    result = analysis.find_force_chains(snapshot)
    plot_chains(snapshot, result, ax=ax,
                title=f"{name}: {result.stats['n_chains']} chains at 2% depth")
plt.show()

work.cleanup()
