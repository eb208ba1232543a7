"""
Your own LAMMPS input's dumps
=============================

The analysis does not need this project's scenes: any LAMMPS run that dumps
its contact forces can be read. Here a short LAMMPS input of the kind a LAMMPS
user writes (320 disks settling under gravity in a box, ``pair_style
granular``, two ``fix wall/gran`` walls, ``compute pair/local`` with ``dump
local`` for the pair forces and a per-atom ``dump custom`` with the walls'
contact columns) is run with the ``lammps`` Python wheel, and its dumps are
read with `forcechains.read_lammps` and `forcechains.iter_lammps_frames`.

SI units (LAMMPS ``units si``: m, kg, s, N), tension positive.
"""

# %%
# The input
# ---------
# Disks of 3 to 5 mm diameter start on a jittered 6 mm grid and fall onto a
# floor between two side walls. They are glass disks 1 cm thick: LAMMPS'
# ``density/disc`` is a mass per area, 2500 kg/m^3 x 0.01 m = 25 kg/m^2. The
# law is a linear spring (1000 N/m) with a dashpot set for a restitution of
# 0.5, a tangential spring with friction 0.5, the same on the walls.
#
# What the analysis needs is in the last block: ``compute property/local``
# for the two atom ids of each pair, ``compute pair/local`` for its force,
# a ``dump local`` of both, and a per-atom dump with the total force, the mass
# and the 8-column ``contacts`` array of each wall fix (1 if touching, the
# force of the wall on the atom, the contact point, the radius). Both dumps
# are written with ``%.16g``: LAMMPS' default ``%g`` keeps 6 digits, too few
# for overlaps of a few micrometres. For a granular pair style, ``pair/local
# fx fy fz`` is the *normal* force on the first atom and ``p1 p2 p3`` the
# *tangential* one (LAMMPS' ``compute_pair_local`` page), so the total is
# their sum.
#
# Dumps every 5000 steps follow the bed as it settles; at the end a ``run 0``
# (a set-up evaluates every force from one state) and two ``write_dump``
# commands give the state we analyse.

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import analysis
import forcechains
from forcechains.figures import plot_chains, plot_sigma3

INPUT = """\
# in.settle: 320 glass disks (diameters 3 to 5 mm, 1 cm thick) settle under
# gravity in a 12 cm wide box with a floor and two side walls.
# Run: lmp -in in.settle -var folder OUT
variable        folder index .

units           si
dimension       2
atom_style      sphere
boundary        f f p
comm_modify     vel yes
region          box block 0 0.12 0 0.10 -0.005 0.005 units box
create_box      1 box

lattice         sq 0.006 origin 0.5 0.5 0.0
region          grid block 0.003 0.117 0.003 0.093 -0.005 0.005 units box
create_atoms    1 region grid
displace_atoms  all random 0.0004 0.0004 0.0 4711 units box
variable        d atom 0.003+0.002*random(0,1,8123)
set             group all diameter v_d
set             group all density/disc 25.0

variable        law string &
                "hooke 1000.0 0.5 tangential linear_history 1000.0 1.0 0.5 damping coeff_restitution"
pair_style      granular
pair_coeff      * * ${law}
fix             floor all wall/gran granular ${law} yplane 0.0 NULL contacts
fix             sides all wall/gran granular ${law} xplane 0.0 0.12 contacts

neighbor        0.0005 bin
neigh_modify    delay 0
timestep        2.0e-5
fix             gravity all gravity 9.81 vector 0 -1 0
fix             move all nve/sphere disc
fix             plane all enforce2d

compute         ke all ke
variable        ke_per_disk equal c_ke/atoms
thermo_style    custom step time atoms v_ke_per_disk
thermo          5000

compute         pl all property/local patom1 patom2
compute         pf all pair/local fx fy fz p1 p2 p3
dump            atoms all custom 5000 ${folder}/atoms.dump id x y z radius vx vy vz fx fy fz mass &
                f_floor[1] f_floor[2] f_floor[3] f_floor[4] f_floor[5] f_floor[6] f_floor[7] &
                f_sides[1] f_sides[2] f_sides[3] f_sides[4] f_sides[5] f_sides[6] f_sides[7]
dump_modify     atoms sort id format float %.16g
dump            pairs all local 5000 ${folder}/pairs.dump index c_pl[1] c_pl[2] &
                c_pf[1] c_pf[2] c_pf[3] c_pf[4] c_pf[5] c_pf[6]
dump_modify     pairs format float %.16g
run             25000

run             0
write_dump      all custom ${folder}/settled.atoms.dump id x y z radius vx vy vz fx fy fz mass &
                f_floor[1] f_floor[2] f_floor[3] f_floor[4] f_floor[5] f_floor[6] f_floor[7] &
                f_sides[1] f_sides[2] f_sides[3] f_sides[4] f_sides[5] f_sides[6] f_sides[7] &
                modify sort id format float %.16g
write_dump      all local ${folder}/settled.pairs.dump index c_pl[1] c_pl[2] &
                c_pf[1] c_pf[2] c_pf[3] c_pf[4] c_pf[5] c_pf[6] modify format float %.16g
"""

# %%
# Run it
# ------
# ``lmp -in in.settle -var folder OUT`` in a shell. From Python,
# `forcechains.lammps` returns a LAMMPS instance of the ``lammps`` wheel after
# loading the ``mpich`` wheel's ``libmpi.so.12``, which a bare ``from lammps
# import lammps; lammps()`` cannot find; its arguments are those of
# ``lammps.lammps``. About 10 s on one core.

work = tempfile.TemporaryDirectory()  # everything this tutorial writes goes here
folder = Path(work.name)
(folder / "in.settle").write_text(INPUT)

lmp = forcechains.lammps(cmdargs=["-log", str(folder / "log.lammps"), "-screen", "none",
                                  "-var", "folder", str(folder)])
lmp.file(str(folder / "in.settle"))
lmp.close()

log = (folder / "log.lammps").read_text().splitlines()
thermo = log[next(k for k, line in enumerate(log) if line.split()[:1] == ["Step"]):]
print("\n".join(thermo[: next(k for k, line in enumerate(thermo) if line.startswith("Loop time"))]))
print(sorted(p.name for p in folder.iterdir()))

# %%
# The column mappings
# -------------------
# ``dump local`` columns carry the names the input gave them, so a mapping
# says which holds what: ``id1``, ``id2`` the pair, ``fx``, ``fy`` its force
# on ``id1`` (a ``+`` sums columns: normal plus tangential). Each wall fix's
# columns in the per-atom dump get a mapping of their own, with ``touching``
# (rows where it is 0 are dropped), the contact point ``cx``, ``cy`` and a
# constant wall id (negative). The same strings are the ``--columns`` and
# ``--wall-columns`` of ``forcechains analyze --format lammps``.

pairs = "id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[4],fy=c_pf[2]+c_pf[5]"
floor = "id1=id,touching=f_floor[1],fx=f_floor[2],fy=f_floor[3],cx=f_floor[5],cy=f_floor[6],wall=-1"
sides = "id1=id,touching=f_sides[1],fx=f_sides[2],fy=f_sides[3],cx=f_sides[5],cy=f_sides[6],wall=-2"

# %%
# The bed as it settles
# ---------------------
# `forcechains.iter_lammps_frames` reads the multi-frame dumps lazily, one
# validated `Snapshot` per timestep, each file's frame matched by timestep.
# ``compute pair/local`` lists every neighbour pair within the cutoff, touching
# or not; rows with zero force that do not touch are dropped and counted (the
# snapshot's ``provenance`` says so). The run is 2D (z = 0 for every atom),
# so the disks are read in the xy plane and eq. (1) takes ``V = pi r^2 t``,
# with ``t = 0.01`` m given to `analysis.find_force_chains`.

THICKNESS = 0.01  # m, the disks' thickness: the same as in density/disc
DT = 2.0e-5  # s, the input's timestep
times, n_contacts, n_chains, in_chains = [], [], [], []
frames = forcechains.iter_lammps_frames(folder / "atoms.dump", folder / "pairs.dump", pairs,
                                        walls=[folder / "atoms.dump"], wall_columns=[floor, sides])
for timestep, frame in frames:
    result = analysis.find_force_chains(frame, thickness=THICKNESS)
    times.append(timestep * DT)
    n_contacts.append(frame.pairs.shape[0] + frame.wall_particles.size)
    n_chains.append(result.stats["n_chains"])
    in_chains.append(result.stats["fraction_in_chains"])
    print(f"t = {timestep * DT:.2f} s: {frame.pairs.shape[0]:3d} pair and "
          f"{frame.wall_particles.size:2d} wall contacts, {result.stats['n_chains']:2d} chains")
print(*frame.provenance.notes, sep="\n")
assert np.allclose(times, 0.1 * np.arange(6))

fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.5, 5), sharex=True, constrained_layout=True)
top.plot(times, n_contacts, "o-")
top.set_ylabel("contacts")
bottom.plot(times, n_chains, "o-", color="C3")
bottom.set_ylabel("force chains")
bottom.set_xlabel("time (s)")
top.set_title("Contacts and chains while the disks settle")
for ax in (top, bottom):
    ax.grid(alpha=0.3)
plt.show()

# %%
# The settled state
# -----------------
# `forcechains.read_lammps` reads one frame (the first with atoms, or
# ``timestep=``). Where the per-atom dump holds the total force on each disk
# (``fx fy``) and its mass, `analysis.force_balance` compares it with the
# contact and wall forces read plus the weight: a contact missing from the
# files would show as a disk out of balance. Written right after a ``run 0``,
# the two dumps balance to round-off; the frames dumped during a run do not
# quite (``compute pair/local`` recomputes the dashpot with the end-of-step
# velocities).

atoms_dump = folder / "settled.atoms.dump"
settled = forcechains.read_lammps(atoms_dump, folder / "settled.pairs.dump", pairs,
                                  walls=[atoms_dump], wall_columns=[floor, sides])
balance = analysis.force_balance(settled)
print(f"timestep {settled.provenance.timestep}: {settled.n_particles} disks, "
      f"{settled.pairs.shape[0]} pair contacts, {settled.wall_particles.size} wall contacts "
      f"(walls {sorted(set(settled.wall_ids.tolist()))})")
print(f"force balance: median residual {balance.median:.1e}, 95th percentile {balance.p95:.1e} "
      f"of each disk's contact forces; gravity {balance.gravity} m/s^2 ({balance.gravity_source})")
assert balance.checked and balance.n_flagged == 0 and balance.p95 < 1e-12
during = analysis.force_balance(frame)
print(f"the last frame dumped during the run: median {during.median:.1e}, "
      f"95th percentile {during.p95:.1e}")

weight = settled.masses.sum() * 9.81
floor_force = settled.wall_forces[settled.wall_ids == -1, 1].sum()
side_force = settled.wall_forces[settled.wall_ids == -2, 1].sum()
print(f"bed weight {weight:.4f} N; upward force of the floor {floor_force:.4f} N, "
      f"of the side walls (friction) {side_force:.4f} N")

# %%
# Its chains
# ----------

result = analysis.find_force_chains(settled, alpha=45.0, thickness=THICKNESS)
stats = result.stats
print(f"highly stressed (eq. 5): {stats['fraction_high_stress']:.3f} of the disks; "
      f"in chains: {stats['fraction_in_chains']:.3f}, "
      f"i.e. {stats['chain_fraction_of_high_stress']:.3f} of the strong network")
print(f"{stats['n_chains']} chains, mean length {stats['mean_length']:.2f} disks, "
      f"longest {stats['max_length']}; mean |sigma3| {stats['mean_abs_sigma3']:.0f} Pa")
assert stats["n_chains"] > 0

figure, (left, right) = plt.subplots(1, 2, figsize=(12, 3.4), constrained_layout=True)
plot_chains(settled, result, ax=left, title=f"{stats['n_chains']} force chains of the settled bed")
plot_sigma3(settled, result, ax=right, title="|sigma3| (Pa), t = 0.01 m")
plt.show()

# %%
# The command line reads the same files the same way, and prints the same
# numbers (with the force balance and what the reading dropped)::
#
#     forcechains analyze --format lammps --particles settled.atoms.dump --contacts settled.pairs.dump \
#       --columns 'id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[4],fy=c_pf[2]+c_pf[5]' --walls settled.atoms.dump \
#       --wall-columns 'id1=id,touching=f_floor[1],fx=f_floor[2],fy=f_floor[3],cx=f_floor[5],cy=f_floor[6],wall=-1' \
#       --wall-columns 'id1=id,touching=f_sides[1],fx=f_sides[2],fy=f_sides[3],cx=f_sides[5],cy=f_sides[6],wall=-2' \
#       --thickness 0.01 --json settled.json

work.cleanup()
