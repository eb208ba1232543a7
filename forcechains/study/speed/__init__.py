"""The speed study (``forcechains study SCENE``, ``make study``): speed against accuracy, sweep by sweep.

`plan` (the sweeps, and which run each setting is measured against) ->
`forcechains.study.runner` -> `measure` (errors and costs of each setting) ->
`tables` (``study.csv``, ``study.md``, ``pareto.png``).
"""
