"""The files a YADE run reads and writes besides its script, and the marker of its log lines.

``fill.csv`` holds the initial disks (`workflow.fill.fill_positions`, the
other engines' too: header ``x,y,radius``, m, Python's exact float text);
disk k (0-based line after the header) is YADE body k and snapshot id k +
1, as LAMMPS numbers it. A ``[fill] state``'s also has ``id`` (kept as the
snapshot id), ``vx, vy`` (m/s) and ``omegaz`` (rad/s). The script writes ``log.yade`` (``log.resume.yade``
when resumed), ``restart/<phase>.yade.gz`` at each phase end and
``restart/indent-<depth>.yade.gz`` after each snapshot but the last, and
per depth ``snapshots/depth-0.0300.particles.csv`` and ``.contacts.csv``
(the CSV interchange, `analysis.io.csvfile`).
"""

from __future__ import annotations

from pathlib import Path

from ..fill import fill_positions
from ..scene import Scene

FILL_FILE = "fill.csv"
LOG_FILE = "log.yade"
RESUME_LOG_FILE = "log.resume.yade"
MARKER = "forcechains:"
"""First word of every log line the driver reads (`workflow.yade.follower`)."""


def write_fill(path: Path, scene: Scene) -> int:
    """Write the initial disks of `scene` to `path`; their number.

    A ``[fill] state`` (`workflow.fill.read_state`) also gives each disk its id, velocity and spin:
    ``id,x,y,radius,vx,vy,omegaz``.
    """
    centres, radii = fill_positions(scene)
    packing = scene.fill.positions
    if packing is not None and packing.is_state:
        rows = [f"{i},{x!r},{y!r},{r!r},{vx!r},{vy!r},{w!r}" for i, (x, y), r, (vx, vy), w in
                zip(packing.ids.tolist(), centres.tolist(), radii.tolist(), packing.velocities.tolist(),
                    packing.spins.tolist())]
        header = "id,x,y,radius,vx,vy,omegaz"
    else:
        rows = [f"{x!r},{y!r},{r!r}" for (x, y), r in zip(centres.tolist(), radii.tolist())]
        header = "x,y,radius"
    path.write_text("\n".join([header, *rows]) + "\n")
    return len(rows)
