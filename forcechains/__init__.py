"""forcechains: the applications built on `analysis` and `workflow`, and the command line.

* `forcechains.cli`: the ``forcechains`` command, one module per subcommand;
* `forcechains.pipeline`: simulate (or resume) a scene, then analyse it;
* `forcechains.report`: the paper's figures and tables of analysed run folders;
* `forcechains.study`: sweeps of scene variants measured against a reference;
* `forcechains.crosscheck`: one scene in both engines, the same statistics;
* `forcechains.figures`: helpers of the figures (point labels that overlap nothing).

`analysis` (importable without LAMMPS, MPI or argparse) and `workflow`
(scene -> engine -> run folder) never import from here.
"""
