"""
Chains through time
===================

The paper sees the number of chains fall as the punch advances and suggests
it "could be due to existing chains breaking down as the punch compresses"
(Section VI), but never follows a chain from one snapshot to the next.
`analysis.track_chains` does: chains of consecutive snapshots that share
enough particles are related, and each group of related chains is one event
(a chain persists, grows, shrinks, ends, begins, splits, merges or
rearranges). This tutorial tracks the chains of the tiny punch scene in
Python, then does the same with the run-folder route of ``forcechains
track`` and draws its figures.

SI units, tension positive; depths are fractions of the bed height.
"""

# %%
# A tiny run with finer snapshots
# -------------------------------
# How well chains can be followed depends on the spacing of the snapshots:
# on the default scene, between 4% and 6% depth, the project measured that
# snapshots 0.5% of the bed height apart continue 77% of the chains from one
# snapshot to the next, and 1% apart 70% (``docs/tracking-spacing/``). So we
# run a copy of ``inputs/punch-tiny.toml`` whose snapshots are every 0.5% of
# the bed height to 5% (11 snapshots), about 25 s on one core.

import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

import analysis
import forcechains
from analysis import ChainStep, track_chains
from forcechains.figures import plot_chains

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
DEPTHS = [round(0.005 * k, 4) for k in range(11)]
scene_text = (ROOT / "inputs" / "punch-tiny.toml").read_text()
depth_line = next(line for line in scene_text.splitlines() if line.startswith("depths ="))
scene = folder / "punch-tiny-fine.toml"
scene.write_text(scene_text.replace(depth_line, f"depths = {DEPTHS}"))
assert tomllib.loads(scene.read_text())["punch"]["depths"] == DEPTHS

run = folder / "tiny-fine"
print(run_forcechains("simulate", str(scene), "--out", str(run)).stderr.splitlines()[-1])

# %%
# Tracking in Python
# ------------------
# A `ChainStep` is the chains of one snapshot (particle ids, in order along
# each chain) with its label, here the depth, and optionally sigma3 and the
# positions, for each chain's mean ``|sigma3|``, centre and orientation.
# `track_chains` relates a chain at one step to a chain at the next when they
# share at least ``min_overlap`` (0.5) of the shorter one's particles, groups
# related chains into events, and gives each chain a track: a one-to-one
# pairing of related chains that makes the sum of their Jaccard indices
# largest says which chain goes on as which.

steps = [ChainStep.from_result(analysis.find_force_chains(snapshot), depth, snapshot.positions)
         for depth, snapshot in analysis.read_run(run)]
tracks = track_chains(steps, min_overlap=0.5)
assert [step.label for step in steps] == DEPTHS

events = tracks.events
columns = ("ends", "begins", "splits", "merges", "rearranges")
print("transition      chains   continue   ends begins splits merges rearr.  change  matched")
for k in range(len(events["change"])):
    continued = events["persists"][k] + events["grows"][k] + events["shrinks"][k]
    counts = " ".join(f"{events[name][k]:6d}" for name in columns)
    print(f"{100 * events['label_from'][k]:4.1f}% -> {100 * events['label_to'][k]:3.1f}%   "
          f"{events['n_chains_from'][k]:2d} -> {events['n_chains_to'][k]:2d}   {continued:8d} {counts}"
          f"  {events['change'][k]:+6d}  {events['matching_rate'][k]:7.2f}")
assert np.array_equal(events["change"], events["n_chains_to"] - events["n_chains_from"])

# %%
# The change in the number of chains splits exactly into five parts: from
# chains ending, beginning, splitting, merging and rearranging. Summed over
# the indentation, the first and third ("ending or splitting") are the
# breakdown of existing chains the paper conjectures, the second and fourth
# ("beginning or merging") the formation of new ones.

parts = {name: int(events[f"from_{name}"].sum()) for name in columns}
print(parts)
print(f"ending or splitting: {parts['ends'] + parts['splits']:+d}, beginning or merging: "
      f"{parts['begins'] + parts['merges']:+d}, rearranging: {parts['rearranges']:+d}; "
      f"net {int(events['change'].sum()):+d} chains from 0% to 5%")
assert sum(parts.values()) == int(events["change"].sum())

# %%
# Lifetimes and survival
# ----------------------
# A track's lifetime is the number of snapshots it spans (a track that reaches
# the last snapshot is censored: its lifetime is a lower bound); survival at a
# depth is the share of the first snapshot's tracks still present.

lifetimes = tracks.lifetimes
print(f"{lifetimes['track'].size} tracks; how many last 1, 2, ... snapshots: "
      f"{np.bincount(lifetimes['lifetime']).tolist()[1:]}; {int(lifetimes['censored'].sum())} reach 5%")
print("survival of the depth-0 tracks:", np.round(tracks.survival, 2).tolist())
share = tracks.particle_steps_in_chain / len(steps)
print(f"disks that are in a chain in every snapshot: {int(np.sum(share == 1))} of {share.size}; "
      f"in none: {int(np.sum(share == 0))}")

# %%
# The tracks on the bed
# ---------------------
# ``tracks.rows`` has one row per chain per snapshot, with its track, age,
# centre (m) and orientation. Drawn over the chains at 5% (`plot_chains` on
# our Axes): each track's centre from its first snapshot to its last,
# coloured by the depth at which it began. Long lines are chains that lived
# through the indentation; a dot is a track seen at one snapshot only.

rows = tracks.rows
last = len(steps) - 1
snapshot = forcechains.Run(run).snapshots[DEPTHS[-1]]
result = analysis.find_force_chains(snapshot)
fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
plot_chains(snapshot, result, ax=ax,
            title="Chains at 5% and their tracks' centres (colour: depth where each began)")
segments, starts = [], []
for track in np.unique(rows["track"]):
    mine = rows["track"] == track
    path = 1e3 * np.column_stack([rows["centre_x"][mine], rows["centre_y"][mine]])  # mm, as the map
    segments.append(path if len(path) > 1 else np.vstack([path, path]))
    starts.append(100 * rows["label"][mine][0])
lines = LineCollection(segments, array=np.array(starts), cmap="viridis", linewidths=2.0)
ax.add_collection(lines)
ends = np.array([segment[-1] for segment in segments])
ax.scatter(ends[:, 0], ends[:, 1], c=starts, cmap="viridis", s=12, zorder=3)
fig.colorbar(lines, ax=ax, label="track began at depth (% of bed height)", shrink=0.8)
plt.show()

# %%
# The run-folder route
# --------------------
# ``forcechains track RUN`` (after ``forcechains analyze RUN``) does the same
# from the analysis documents, for the whole bed and for the chains under the
# punch (those more than half of whose particles' centres lie in a window
# three punch widths wide and deep, moving down with the punch), and writes
# ``RUN/tracks/``. In Python that is `analysis.runs.tracks.track_run`,
# `write_run_tracks` for the tables and
# `forcechains.figures.tracks.draw_run_tracks` for the figures.

from analysis.runs.tracks import track_run, write_run_tracks
from forcechains.figures.tracks import draw_run_tracks

print(run_forcechains("analyze", str(run)).stdout.splitlines()[-1])
run_tracks = track_run(run)
write_run_tracks(run_tracks)
out = draw_run_tracks(run_tracks)
print(sorted(str(p.relative_to(run)) for p in out.rglob("*") if p.is_file()))
assert np.array_equal(run_tracks.whole.events["change"], events["change"])
under, crossing = run_tracks.under.events, run_tracks.crossings()
print(f"under the punch: {under['n_chains_from'][0]} chains at 0%, {under['n_chains_to'][-1]} at 5%; "
      f"ending or splitting {int(under['from_ends'].sum() + under['from_splits'].sum()):+d}, "
      f"beginning or merging {int(under['from_begins'].sum() + under['from_merges'].sum()):+d}; "
      f"{int(crossing['ends_leaving'].sum())} of the ends and {int(crossing['begins_entering'].sum())} "
      "of the begins are chains crossing the window's edge")

# %%
# The figures ``draw_run_tracks`` wrote: the age map (the chains at the
# deepest snapshot coloured by how much indentation their track has lasted,
# the window under the punch dashed) and the events per transition with the
# five contributions stacked.

for name in ("age-map.png", "events.png"):
    image = plt.imread(out / name)
    size = (image.shape[1] / 110, image.shape[0] / 110)  # inches, as drawn
    fig, ax = plt.subplots(figsize=size, constrained_layout=True)
    ax.imshow(image)
    ax.set_axis_off()
    plt.show()

# %%
# With about 20 chains in a 350-disk bed the counts are small and one run
# answers nothing about the paper's conjecture; on the default scene, over
# three seeds, the project found as many chains forming as breaking down, so
# that the count stays level (``docs/tracking-spacing/``).

work.cleanup()
