"""Studies: sweeps of scene variants run from one base, measured against a reference.

`plan` (the variants of a scene, and which run each setting is measured
against) -> `runner` (the runs, several at a time, resumable) -> `measure`
(errors and costs of each setting) -> `tables` (``study.csv``, ``study.md``,
``pareto.png``).
"""
