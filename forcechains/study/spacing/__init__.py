"""The spacing study (``forcechains study SCENE --plan spacing``): how often a chain is followed, and at what cost.

`plan` (per seed a bed, and a coarse and a fine branch of it) ->
`forcechains.study.runner` -> `measure` (the branches tracked; matching rate
against spacing, and what the finer snapshots' set-ups do) -> `tables`
(``spacing.md``, ``matching.csv``, ``setups.csv``, ``matching.png``).
"""
