"""The factor study (``forcechains study SCENE --plan factors``, ``make factors``): one modelling choice at a time.

`plan` (the factors, one run per seed) -> `forcechains.study.runner` ->
`measure` (Section VI's numbers, the bed, the alignment, the readings of
each run) -> `tables` (``runs.csv``, ``factors.csv``, ``factors.md``,
``shifts.png``).
"""
