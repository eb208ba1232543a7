"""Chain tracking: follow each force chain from one snapshot (step) to the next.

The project's rules (the documentation's page "How chains are tracked", docs/method/tracking.md), in short:

* Chains a (step t) and b (step t+1) sharing s = |a ∩ b| particle ids are
  *related* when s >= 1 and the overlap coefficient s / min(|a|, |b|) is at
  least `min_overlap` (`MIN_OVERLAP` = 0.5); their Jaccard index is
  J = s / (|a| + |b| - s).
* Every connected component of the bipartite graph of related chains is one
  *event*; with p chains of step t and q of step t+1 it ``ends`` (1, 0),
  ``begins`` (0, 1), ``persists``, ``grows`` or ``shrinks`` (1, 1: equal,
  longer, shorter), ``splits`` (1, >= 2), ``merges`` (>= 2, 1) or
  ``rearranges`` (>= 2, >= 2). The change in the number of chains is split
  into the contributions of ends, begins, splits, merges and rearrangements;
  each is the sum of q - p over the events of its class, so they add up to it.
* The *continuation* of a transition is the one-to-one pairing of related
  chains that maximises the sum of J. A continued chain keeps its track; every
  other chain starts a new one. Tracks are numbered in order of first
  appearance (within a step, in chain index order).

Choices where the rules leave room
----------------------------------
* A chain must have at least one particle: an empty chain is an `InputError`
  (the finder never makes one, and it would have no centre, no orientation
  and no overlap with anything). A particle listed twice in the same chain is
  an `InputError` too, as is a particle in two chains.
* Ids and chain members must be integer arrays (an array of floats is an
  `InputError`, not silently truncated); `sigma3` must have shape (N,) and
  `positions` (N, 2) or (N, 3).
* `min_overlap` must lie in [0, 1]; 0 relates every pair sharing a particle.
  The overlap test is ``s / min(|a|, |b|) >= min_overlap`` on the correctly
  rounded quotient, so a ratio equal to a decimal threshold (3/10 at 0.3)
  passes.
* Ties between optimal continuations: where one side of a component has a
  single chain, the related pair of largest J is taken, ties by smallest
  (chain at t, chain at t+1); otherwise `scipy.optimize.linear_sum_assignment`
  decides.
* Survival is NaN at every step when step 0 has no chains (the fraction of
  zero tracks is undefined), as the matching rate is NaN for a transition from
  a step without chains.
* The count columns of `ChainTracks.events` follow `EVENT_COUNT_COLUMNS`
  (persists, grows, shrinks, splits, merges, ends, begins, rearranges); the
  arrival and departure classes also take the values `INITIAL` (the chains of
  step 0) and `FINAL` (the chains of the last step).
* The results are read-only: every array of a `ChainTracks` is made
  non-writeable (the dicts holding them are plain dicts).
"""

from .events import (
           CLASSES,
           CONTRIBUTIONS,
           EVENT_COUNT_COLUMNS,
           FINAL,
           INITIAL,
           MIN_OVERLAP,
           Continuation,
)
from .steps import ChainStep
from .tracks import ChainTracks, csv_text, track_chains

__all__ = ["CLASSES", "CONTRIBUTIONS", "EVENT_COUNT_COLUMNS", "FINAL", "INITIAL", "MIN_OVERLAP", "ChainStep",
           "ChainTracks", "Continuation", "csv_text", "track_chains"]
