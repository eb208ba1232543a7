"""The LIGGGHTS engine: scene -> commands (`commands`, `data`), the run (`run`, `process`, `follower`), snapshots (`snapshots`).

`ENGINE` is what `forcechains simulate --engine liggghts` calls (`workflow.engine.Engine`).
"""

from .run import ENGINE

__all__ = ["ENGINE"]
