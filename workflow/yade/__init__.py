"""The YADE engine: the law (`law`), scene -> script (`commands`, `program`, `data`), the run (`run`, `process`,
`follower`), snapshots (`snapshots`).

`ENGINE` is what `forcechains simulate --engine yade` calls (`workflow.engine.Engine`).
"""

from .run import ENGINE

__all__ = ["ENGINE"]
