"""
Run the tiny punch scene and read its run
=========================================

`forcechains simulate` runs a scene file in LAMMPS: disks poured into a box,
settled, levelled, settled again, then a flat punch pushed into the bed at
constant speed, with a snapshot of every contact force at each requested
depth. Here the tiny scene, ``inputs/punch-tiny.toml`` (Table I's physics in a
box one tenth of the paper's: about 350 disks), is simulated, then its run
folder is read in Python with `forcechains.Run` and `analysis.read_run`, its
chains found at every depth and drawn at two, and the punch force plotted.

SI units (m, N, Pa), tension positive: sigma3 < 0 in a compressed disk.
"""

# %%
# Simulate
# --------
# In a shell this is ``forcechains simulate inputs/punch-tiny.toml --out
# runs/tiny``; here the same command runs in a subprocess (``python -m
# forcechains`` is the ``forcechains`` command), into a temporary folder. It
# takes about 30 s on one core. The lines it prints are the time-step checks
# against the collision times of the scene's springs, and where the run went.

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import analysis
import forcechains
from forcechains.figures import plot_chains, plot_evolution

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
folder = Path(work.name) / "tiny"
start = time.perf_counter()
done = run_forcechains("simulate", str(ROOT / "inputs" / "punch-tiny.toml"), "--out", str(folder))
print(done.stdout + done.stderr)
print(f"simulated in {time.perf_counter() - start:.0f} s of wall time")

# %%
# The run folder
# --------------
# It holds the generated LAMMPS input ``in.lammps`` (``lmp -in in.lammps``
# runs the same phases), a copy of the scene, the logs, ``forces.csv`` (the
# punch and wall forces every 200 steps), restart files, and per depth a
# snapshot ``snapshots/depth-0.0300.npz`` beside LAMMPS' own dumps of the
# same step.

for path in sorted(folder.iterdir()):
    print(path.name + ("/" if path.is_dir() else ""))
print(*sorted(p.name for p in (folder / "snapshots").iterdir())[:6], "...", sep="\n")

# %%
# Read it in Python
# -----------------
# `forcechains.Run` is the folder as one object, each part read when first
# asked for: the typed scene, the disk thickness (the one used for the
# volumes of eq. (1)), the snapshot depths (fractions of the bed height,
# measured from the punch's first contact), the snapshots by depth, and the
# punch force.

run = forcechains.Run(folder)
print(run)
print(f"thickness {run.thickness} m, bed height {run.bed_height} m, "
      f"punch width {run.scene.punch.width} m, punch speed {run.scene.punch.velocity} m/s")
print("depths:", run.depths)
first = run.snapshots[0.0]
print(f"depth 0: {first.n_particles} disks, {first.pairs.shape[0]} contacts, "
      f"{first.wall_particles.size} wall contacts (walls {sorted(set(first.wall_ids.tolist()))}: "
      "-1 bottom, -2 sides, -3 punch)")
assert run.depths == [round(0.01 * k, 2) for k in range(11)]

# %%
# The chains at every depth
# -------------------------
# `analysis.read_run` yields ``(depth, Snapshot)`` in depth order; each
# snapshot carries the run's thickness, so `analysis.find_force_chains` gives
# the stresses in Pa, as ``forcechains analyze RUN`` does. The table is the
# paper's Figs. 12-14 for this bed.

depths, results, snapshots = [], [], []
for depth, snapshot in analysis.read_run(folder):
    depths.append(depth)
    snapshots.append(snapshot)
    results.append(analysis.find_force_chains(snapshot, alpha=45.0))

keys = ("fraction_high_stress", "fraction_in_chains", "n_chains", "mean_length")
table = {key: np.array([r.stats[key] for r in results], dtype=float) for key in keys}
print("depth   highly stressed   in chains   chains   mean length")
for k, depth in enumerate(depths):
    print(f"{100 * depth:4.0f}%   {table['fraction_high_stress'][k]:15.3f}   "
          f"{table['fraction_in_chains'][k]:9.3f}   {table['n_chains'][k]:6.0f}   "
          f"{table['mean_length'][k]:11.2f}")
assert all(r.stats["n_chains"] > 0 for r in results)

plot_evolution(100 * np.array(depths), table)
plt.show()

# %%
# With 350 disks the numbers move from depth to depth by a few chains either
# way. A bed this small is biased too: the project's speed-against-accuracy
# study (``docs/study/``) measured the statistics of 350-disk beds 7-13% off
# those of 4,000 disks, and 1,400 disks within 0.6%. The tiny scene is for
# trying things out, not for results.
#
# Two depths side by side
# -----------------------
# The chains at the punch's first contact and at 10% of the bed height, whole
# bed; the punch sits at the top centre, between x = 45.7 and 55.9 mm.

figure, axes = plt.subplots(2, 1, figsize=(9, 8), constrained_layout=True)
for ax, k in zip(axes, (0, len(depths) - 1)):
    plot_chains(snapshots[k], results[k], ax=ax,
                title=f"depth {100 * depths[k]:.0f}%: {results[k].stats['n_chains']} chains")
plt.show()

# %%
# The punch force
# ---------------
# ``run.forces`` is ``forces.csv``'s depth (fraction of the bed height), the
# vertical force of the bed on the punch (N, upward positive) and the time
# (s). Set against the bed's weight (disk masses ``rho pi r^2 t``), it says
# how hard the punch presses compared with gravity.

depth, force, seconds = run.forces
density = run.scene.particles.density
weight = density * np.pi * np.sum(first.radii**2) * run.thickness * 9.81
print(f"bed weight {weight:.2f} N; punch force at 10%: {force[-1]:.2f} N, "
      f"{force[-1] / weight:.3f} of the weight")

fig, ax = plt.subplots(figsize=(6.5, 4), constrained_layout=True)
ax.plot(1e3 * depth * run.bed_height, force, "-", linewidth=1)
for value in run.depths:
    ax.axvline(1e3 * value * run.bed_height, color="0.85", linewidth=0.6, zorder=0)
ax.set_xlabel("punch displacement (mm)")
ax.set_ylabel("force of the bed on the punch (N)")
ax.set_title("Punch force (grey: the snapshots)")
ax.grid(alpha=0.3)
plt.show()

work.cleanup()
