"""The independent plain-loop references the fast path is tested against: the finder (`finder`: eqs. 1-7 and
Section V, `reference_force_chains`) and the chain tracking (`tracking`: `reference_track_chains`)."""

from .finder import reference_force_chains
from .tracking import reference_track_chains

__all__ = ["reference_force_chains", "reference_track_chains"]
