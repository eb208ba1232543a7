"""Studies: scene variants run from one base scene, measured, and written up as tables and figures.

Three studies, one shape, all under ``forcechains study SCENE --plan NAME``:

* `speed` (speed against accuracy: time step, springs, ingredients, snapshots, scale, alpha),
* `factors` (which modelling choices move Section VI's numbers),
* `spacing` (snapshot spacing and chain tracking).

Each is a folder of three modules: ``plan`` (the runs: scene variants of the
base scene, `scenes.PlannedRun`), ``measure`` (what the finished runs say) and
``tables`` (the files written). All three read the base scene with
`scenes.read_scene_data` and run their plans through `runner` (one core per
run, several at a time, resumable).
"""
