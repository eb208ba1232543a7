"""
Analyse one snapshot
====================

One state of a 2D granular bed, written by any DEM code as two CSV files (the
project's interchange format), read with `analysis.read_csv`, searched for
force chains with `analysis.find_force_chains`, summarised with the numbers of
the paper's Section VI and drawn with `forcechains.figures.plot_chains` and
`forcechains.figures.plot_sigma3`.

SI units throughout (m, N, Pa), tension positive: a compressed disk has a
negative minor principal stress sigma3 (Peters et al. 2005, eqs. 2-3).
"""

# %%
# Two CSV files, as your code would write them
# --------------------------------------------
# The interchange is two files. ``particles.csv`` holds a header and at least
# ``id,x,y,radius`` (m). ``contacts.csv`` holds ``i,j,fx,fy`` (N), the force
# **on i due to j**, each contact once; ``j`` receives the opposite force. A
# negative ``j`` is a wall: the force acts on ``i`` alone, and the contact
# point ``cx,cy`` (m) is then required. For a pair without a point the
# analysis puts it on the line of centres at ``r_i - delta/2`` from ``i``'s
# centre (``delta`` the overlap), which is what we write here explicitly.
#
# The disks come from `analysis.testing.synthetic_packing`: 600 disks with
# Table I's radii (1.27 to 2.54 mm) on a jittered triangular lattice, whose
# contact forces grow with depth like a bed under gravity and vary randomly
# from contact to contact; the bottom row rests on a wall (id -1). It is a
# stand-in with realistic force heterogeneity, not a bed in equilibrium:
# tutorial 2 analyses a simulated one.

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import analysis
from analysis.testing import synthetic_packing
from forcechains.figures import plot_chains, plot_sigma3

work = tempfile.TemporaryDirectory()  # everything this tutorial writes goes here
folder = Path(work.name)

bed = synthetic_packing(600, seed=1)
x, r = bed.positions, bed.radii
i, j = bed.pairs[:, 0], bed.pairs[:, 1]
branch = x[j] - x[i]
distance = np.linalg.norm(branch, axis=1)
overlap = r[i] + r[j] - distance
point = x[i] + ((r[i] - overlap / 2) / distance)[:, None] * branch

np.savetxt(folder / "particles.csv", np.column_stack([bed.ids, x, r]), delimiter=",",
           fmt=["%d", "%.17g", "%.17g", "%.17g"], header="id,x,y,radius", comments="")
pair_rows = np.column_stack([bed.ids[i], bed.ids[j], bed.forces, point])
wall_rows = np.column_stack([bed.ids[bed.wall_particles], bed.wall_ids,
                             bed.wall_forces, bed.wall_points])
np.savetxt(folder / "contacts.csv", np.vstack([pair_rows, wall_rows]),
           fmt=["%d", "%d"] + ["%.17g"] * 4, delimiter=",", header="i,j,fx,fy,cx,cy", comments="")

for name in ("particles.csv", "contacts.csv"):
    lines = (folder / name).read_text().splitlines()
    print(f"{name}: {len(lines) - 1} rows")
    print("\n".join(lines[:3]))

# %%
# Read and search
# ---------------
# `analysis.read_csv` checks the files (a missing column, a NaN, an unknown
# id, a pair whose centres are more than 1% beyond touching: one error naming
# the file and line) and returns a `Snapshot`. `analysis.find_force_chains`
# computes each disk's stress, eq. (1), with the volume of a disk
# ``V = pi r^2 t``; a CSV carries no thickness, so we give the project's
# ``t = 0.0254`` m (1 in) and get sigma3 in Pa (without it: N/m per unit
# thickness). Then the principal stresses, eqs. (2)-(4); the strong network,
# eq. (5) (``|sigma3|`` strictly above its mean); the links of eqs. (6)-(7) at
# the paper's search angle alpha = 45 degrees; and the walks of Section V.

snapshot = analysis.read_csv(folder / "particles.csv", folder / "contacts.csv")
result = analysis.find_force_chains(snapshot, alpha=45.0, thickness=0.0254)

assert snapshot.n_particles == 600
assert result.stats["n_contacts"] == bed.pairs.shape[0]
assert result.stats["n_chains"] > 0
print(f"{snapshot.n_particles} disks, {result.stats['n_contacts']} contacts, "
      f"{result.stats['n_wall_contacts']} wall contacts")
print(f"sigma3 from {result.sigma3.min():.3g} Pa to {result.sigma3.max():.3g} Pa; "
      f"mean |sigma3| = {result.stats['mean_abs_sigma3']:.3g} Pa (the eq. (5) threshold)")

# %%
# Section VI's numbers
# --------------------
# The paper reports (Figs. 12-15) the share of particles in the strong network
# and in chains, the share of the strong network that is in chains ("only
# approximately half"), the number of chains, their mean length (4.55 to 4.75
# particles) and an exponential length distribution. ``result.stats`` holds
# them; the decay length ``lambda`` is the maximum-likelihood fit of
# ``P(L = k) = (1 - q) q^(k - 3)``, ``q = exp(-1/lambda)``, with its standard
# error.

stats = result.stats
rows = [
    ("highly stressed (eq. 5), share of particles", f"{stats['fraction_high_stress']:.3f}"),
    ("in chains, share of particles", f"{stats['fraction_in_chains']:.3f}"),
    ("in chains, share of the strong network", f"{stats['chain_fraction_of_high_stress']:.3f}"),
    ("number of chains", f"{stats['n_chains']}"),
    ("mean chain length (particles)", f"{stats['mean_length']:.2f}"),
    ("longest chain (particles)", f"{stats['max_length']}"),
    ("decay length (particles)",
     f"{stats['decay_length']:.2f} +- {stats['decay_length_stderr']:.2f}"),
]
for name, value in rows:
    print(f"{name:<46} {value}")
print("chain lengths:", stats["length_histogram"])
outside = stats["strong_network"]["outside_chains"]
print(f"highly stressed disks in no chain: {outside['isolated']} isolated, "
      f"{outside['pairs']} in pairs, {outside['larger']} in larger clusters")

# %%
# Each chain is a list of particle ids, ordered along the chain; ``chain_id``
# gives, per particle, the index of its chain (-1: none).

longest = max(result.chains, key=len)
print(f"the longest chain, {len(longest)} disks:", longest.tolist())
order = np.argsort(snapshot.ids)
rows_of_chain = order[np.searchsorted(snapshot.ids[order], longest)]  # along the chain
print("their sigma3 along the chain (Pa):", np.round(result.sigma3[rows_of_chain]).tolist())

# %%
# The chains and the stress field
# -------------------------------
# The figure functions draw on an Axes you give: left, the particles in chains
# (red, each chain a black polyline: the paper's Figs. 10-11); right, every
# particle coloured by ``|sigma3|`` on a log scale (Fig. 4).

figure, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
plot_chains(snapshot, result, ax=left, title=f"{stats['n_chains']} force chains, alpha = 45 deg")
plot_sigma3(snapshot, result, ax=right, title="|sigma3| (Pa), t = 0.0254 m")
plt.show()

# %%
# The search angle alpha of eqs. (6)-(7) is a definition, not an accuracy
# setting: report it with the numbers. On this bed a narrower alpha accepts
# fewer links, and so fewer and shorter chains:

for alpha in (30.0, 45.0, 60.0):
    s = analysis.find_force_chains(snapshot, alpha=alpha, thickness=0.0254).stats
    print(f"alpha = {alpha:4.0f} deg: {s['n_chains']:3d} chains, {s['fraction_in_chains']:.3f} "
          f"of the disks in chains, mean length {s['mean_length']:.2f}")

work.cleanup()
