"""Independent, loop-based reference implementation of chain tracking.

Written from the project's tracking rules ("How chains are tracked") alone,
with plain Python loops, the standard library and exact rational arithmetic
(`fractions.Fraction`) for the Jaccard indices, so that the fast tracker can
be tested against it. Only `InputError` is shared with the rest of the
package. It is meant for small inputs: the continuation is found by
exhaustive search over every one-to-one matching of each component.

Rules, in the order they are applied (one transition t -> t+1 at a time):

* chains a (step t) and b (step t+1) share s = |a & b| particle ids; their
  Jaccard index is J = s / (|a| + |b| - s) and their overlap coefficient
  o = s / min(|a|, |b|). They are *related* when s >= 1 and o >= min_overlap,
  where o is the correctly rounded float s / min(|a|, |b|) compared with the
  float min_overlap (so o = 1/10 is related at min_overlap = 0.1);
* the connected components of the bipartite "related" graph (found here by
  union-find) are the events, classified by their p chains of step t and q
  chains of step t+1: ends (1, 0), begins (0, 1), persists / grows / shrinks
  (1, 1: by length), splits (1, >= 2), merges (>= 2, 1), rearranges
  (>= 2, >= 2);
* the continuation is a one-to-one matching of related pairs of maximum total
  J. When several matchings are optimal (a total within 1e-12 of the best,
  the totals being exact rationals), this implementation takes the one whose
  sorted list of (chain_t, chain_t1) pairs is lexicographically smallest;
  that choice decomposes over the components (a smaller list in one
  component gives a smaller merged list), so it is made component by
  component. The spec leaves this choice open;
* a chain of step t+1 continued from a chain of step t takes its track, every
  other chain starts a new track; new track ids are handed out in order of
  first appearance, in chain index order within a step.
"""

from __future__ import annotations

import math
import operator
from fractions import Fraction

from ..errors import InputError

_TIE = 1e-12
"""Matchings whose total J is within this of the best one count as optimal."""

_CLASSES = ("persists", "grows", "shrinks", "splits", "merges", "ends", "begins", "rearranges")


# --------------------------------------------------------------------------- input


def _tolist(value):
    """A NumPy array (or anything with ``tolist``) as nested Python lists."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def _as_int(value, label, what):
    """An integer id (Python or NumPy integer, not bool, not float)."""
    if isinstance(value, bool):
        raise InputError(f"step label {label}: {what} {value!r} is not an integer id")
    try:
        return operator.index(value)
    except TypeError:
        raise InputError(f"step label {label}: {what} {value!r} is not an integer id") from None


def _as_float(value, label, what):
    """A real number as a Python float."""
    if isinstance(value, bool):
        raise InputError(f"step label {label}: {what} {value!r} is not a number")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"step label {label}: {what} {value!r} is not a number") from None


def _sample(ids):
    """Up to 5 of the ids (the smallest), as a short text."""
    ordered = sorted(ids)
    text = ", ".join(str(i) for i in ordered[:5])
    if len(ordered) > 5:
        text += ", ..."
    return text


def _plural(n):
    return f"{n} id" if n == 1 else f"{n} ids"


def _read_step(index, step):
    """One step as plain Python data; checks that need only this step."""
    if not isinstance(step, dict):
        raise InputError(f"step {index}: expected a dict with label, ids and chains, got {type(step).__name__}")
    for key in ("label", "ids", "chains"):
        if key not in step:
            raise InputError(f"step {index}: missing key {key!r}")
    raw_label = step["label"]
    if isinstance(raw_label, bool):
        raise InputError(f"step {index}: label {raw_label!r} is not a number")
    try:
        label = float(raw_label)
    except (TypeError, ValueError):
        raise InputError(f"step {index}: label {raw_label!r} is not a number") from None

    raw_ids = _tolist(step["ids"])
    try:
        raw_ids = list(raw_ids)
    except TypeError:
        raise InputError(f"step label {label}: ids must be a list of integers") from None
    ids = [_as_int(i, label, "particle id") for i in raw_ids]

    raw_chains = _tolist(step["chains"])
    try:
        raw_chains = list(raw_chains)
    except TypeError:
        raise InputError(f"step label {label}: chains must be a list of lists of ids") from None
    chains = []
    for k, chain in enumerate(raw_chains):
        chain = _tolist(chain)
        try:
            chain = list(chain)
        except TypeError:
            raise InputError(f"step label {label}: chain {k} must be a list of ids") from None
        chains.append([_as_int(i, label, f"member of chain {k}") for i in chain])

    sigma3 = step.get("sigma3")
    if sigma3 is not None:
        sigma3 = _tolist(sigma3)
        try:
            sigma3 = list(sigma3)
        except TypeError:
            raise InputError(f"step label {label}: sigma3 must be a list of floats") from None
        sigma3 = [_as_float(v, label, "sigma3 value") for v in sigma3]

    positions = step.get("positions")
    if positions is not None:
        positions = _tolist(positions)
        try:
            positions = [list(_tolist(row)) for row in positions]
        except TypeError:
            raise InputError(f"step label {label}: positions must be an (N, d) list of floats") from None
        positions = [[_as_float(v, label, "position component") for v in row] for row in positions]

    return {"label": label, "ids": ids, "chains": chains, "sigma3": sigma3, "positions": positions}


def _validate(steps):
    """Raise `InputError` for the first problem found, step by step."""
    n = len(steps)
    if n < 2:
        raise InputError(f"tracking needs at least two snapshots, got {n}")
    first = steps[0]
    first_set = set(first["ids"])
    for step in steps:
        label = step["label"]
        ids = step["ids"]
        if step is not first:
            this_set = set(ids)
            if this_set != first_set:
                only_first = first_set - this_set
                only_this = this_set - first_set
                parts_first = f"{_plural(len(only_first))} only in step label {first['label']}"
                if only_first:
                    parts_first += f" ({_sample(only_first)})"
                parts_this = f"{_plural(len(only_this))} only in step label {label}"
                if only_this:
                    parts_this += f" ({_sample(only_this)})"
                raise InputError(
                    f"step label {label} has a different id set from step label {first['label']}: "
                    f"{parts_first}, {parts_this}"
                )
        seen = set()
        for i in ids:
            if i in seen:
                raise InputError(f"step label {label}: duplicate particle id {i}")
            seen.add(i)
        owner = {}
        for k, chain in enumerate(step["chains"]):
            for i in chain:
                if i not in seen:
                    raise InputError(f"step label {label}: chain {k} member {i} is not a particle id of the step")
                if i in owner:
                    if owner[i] == k:
                        raise InputError(f"step label {label}: particle id {i} appears twice in chain {k}")
                    raise InputError(f"step label {label}: particle id {i} is in two chains ({owner[i]} and {k})")
                owner[i] = k
        if step["sigma3"] is not None and len(step["sigma3"]) != len(ids):
            raise InputError(
                f"step label {label}: sigma3 has {len(step['sigma3'])} values for {len(ids)} particle ids"
            )
        if step["positions"] is not None:
            positions = step["positions"]
            if len(positions) != len(ids):
                raise InputError(f"step label {label}: positions has {len(positions)} rows for {len(ids)} particle ids")
            dims = {len(row) for row in positions}
            if len(dims) > 1 or (dims and dims.pop() not in (2, 3)):
                raise InputError(f"step label {label}: positions must have 2 or 3 columns")


# --------------------------------------------------------------------------- relations


def _related_pairs(chains_t, chains_t1, min_overlap):
    """{(a, b): J as a Fraction} for every related pair."""
    sets_t1 = [set(b) for b in chains_t1]
    related = {}
    for a, chain_a in enumerate(chains_t):
        set_a = set(chain_a)
        for b, set_b in enumerate(sets_t1):
            shared = 0
            for i in set_a:
                if i in set_b:
                    shared += 1
            if shared < 1:
                continue
            overlap = shared / min(len(set_a), len(set_b))
            if overlap >= min_overlap:
                related[(a, b)] = Fraction(shared, len(set_a) + len(set_b) - shared)
    return related


def _components(n_t, n_t1, related):
    """Connected components as (sorted chains of t, sorted chains of t+1), by union-find.

    Nodes 0..n_t-1 are the chains of step t, n_t..n_t+n_t1-1 those of step t+1.
    Components are listed in order of their smallest node.
    """
    parent = list(range(n_t + n_t1))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in related:
        ra, rb = find(a), find(n_t + b)
        if ra != rb:
            if ra < rb:
                parent[rb] = ra
            else:
                parent[ra] = rb
    groups = {}
    order = []
    for node in range(n_t + n_t1):
        root = find(node)
        if root not in groups:
            groups[root] = ([], [])
            order.append(root)
        if node < n_t:
            groups[root][0].append(node)
        else:
            groups[root][1].append(node - n_t)
    return [groups[root] for root in order]


def _classify(chains_from, chains_to, lengths_t, lengths_t1):
    p, q = len(chains_from), len(chains_to)
    if p == 1 and q == 0:
        return "ends"
    if p == 0 and q == 1:
        return "begins"
    if p == 1 and q == 1:
        before, after = lengths_t[chains_from[0]], lengths_t1[chains_to[0]]
        if after == before:
            return "persists"
        return "grows" if after > before else "shrinks"
    if p == 1:
        return "splits"
    if q == 1:
        return "merges"
    return "rearranges"


def _best_matchings(chains_from, related):
    """Exhaustive search over the one-to-one matchings of one component.

    Returns (best total J as a Fraction, lexicographically smallest optimal
    sorted pair list, whether it is the only optimal matching).
    """
    options = {}
    for a in chains_from:
        options[a] = sorted(b for (x, b) in related if x == a)
    state = {"best": None, "optimal": []}
    used = set()
    current = []

    def record(total):
        best = state["best"]
        if best is None or total > best:
            state["best"] = total
            kept = [(t, m) for (t, m) in state["optimal"] if float(total - t) <= _TIE]
            state["optimal"] = kept + [(total, list(current))]
        elif float(best - total) <= _TIE:
            state["optimal"].append((total, list(current)))

    def recurse(position, total):
        if position == len(chains_from):
            record(total)
            return
        a = chains_from[position]
        recurse(position + 1, total)  # a left unmatched
        for b in options[a]:
            if b in used:
                continue
            used.add(b)
            current.append((a, b))
            recurse(position + 1, total + related[(a, b)])
            current.pop()
            used.discard(b)

    recurse(0, Fraction(0))
    optimal = [sorted(m) for (_, m) in state["optimal"]]
    optimal.sort()
    return state["best"], optimal[0], len(optimal) == 1


# --------------------------------------------------------------------------- per chain


def _chain_geometry(chain, index_of, sigma3, positions):
    """(centre_x, centre_y, centre_z, mean |sigma3|, orientation in degrees)."""
    nan = float("nan")
    cx = cy = cz = nan
    orientation = nan
    if positions is not None and chain:
        rows = [positions[index_of[i]] for i in chain]
        d = len(rows[0])
        cx = math.fsum(r[0] for r in rows) / len(rows)
        cy = math.fsum(r[1] for r in rows) / len(rows)
        if d == 3:
            cz = math.fsum(r[2] for r in rows) / len(rows)
        dx = rows[-1][0] - rows[0][0]
        dy = rows[-1][1] - rows[0][1]
        if not (dx == 0.0 and dy == 0.0):
            angle = math.degrees(math.atan2(dy, dx))
            if angle < 0.0:
                angle += 180.0
            if angle >= 180.0:
                angle -= 180.0
            if angle >= 180.0 or angle < 0.0:  # rounding at the edges
                angle = 0.0
            orientation = angle
    mean_sigma = nan
    if sigma3 is not None and chain:
        mean_sigma = math.fsum(abs(sigma3[index_of[i]]) for i in chain) / len(chain)
    return cx, cy, cz, mean_sigma, orientation


# --------------------------------------------------------------------------- driver


def reference_track_chains(steps, min_overlap=0.5) -> dict:
    """Track force chains through a sequence of snapshots, by the project's rules.

    Parameters
    ----------
    steps : list of dict
        ``{"label": float, "ids": list[int], "chains": list[list[int]],
        "sigma3": list[float] | None, "positions": list[list[float]] | None}``;
        NumPy arrays are accepted anywhere (converted with ``tolist``), and a
        missing ``sigma3`` / ``positions`` key means None.
    min_overlap : float
        Two chains are related when they share s >= 1 particles and
        s / min(lengths) >= min_overlap (float comparison). Not validated: a
        value <= 0 relates every pair sharing a particle, a value > 1 (or NaN)
        relates none.

    Returns
    -------
    dict of plain Python data:

    ``rows``
        one dict per chain per step (by step, then chain index) with step,
        label, chain, track, age, length, arrival, departure, centre_x,
        centre_y, centre_z (NaN in 2D or without positions), mean_abs_sigma3
        (NaN without sigma3), orientation_deg (in [0, 180); NaN without
        positions or when the end-to-end vector has a zero xy part).
    ``events``
        one dict per transition: step_from, label_from, label_to,
        n_chains_from, n_chains_to, a count per class, the five from_*
        contributions, change = n_chains_to - n_chains_from, matching_rate
        (None when step t has no chains).
    ``continuations``
        per transition ``{"pairs", "total_jaccard", "unique"}``: the optimal
        one-to-one matching (exhaustive search), its total J as a float, and
        whether no other matching comes within 1e-12 of it. Among several
        optimal matchings the lexicographically smallest sorted pair list is
        taken (the spec leaves the choice open).
    ``lifetimes``
        list indexed by track id of ``{"first", "last", "lifetime", "censored"}``.
    ``survival``
        S floats: the fraction of the tracks of step 0 still present at step
        d; all NaN when step 0 has no chains (0/0).
    ``particle_steps``
        dict particle id -> number of steps in which it is in a chain
        (keys in ascending id order).

    Raises
    ------
    InputError
        fewer than two steps, a step whose id set differs from step 0's,
        duplicate ids, a chain member that is not an id of its step, a
        particle in two chains of a step (or twice in one chain), and, beyond
        the spec's list, malformed steps (missing keys, non-integer ids,
        non-numeric values, sigma3 / positions not matching the ids, positions
        not 2 or 3 columns).
    """
    raw = _tolist(steps)
    if isinstance(raw, (str, bytes, dict)):
        raise InputError("tracking needs a list of snapshots")
    try:
        raw = list(raw)
    except TypeError:
        raise InputError("tracking needs a list of snapshots") from None
    if len(raw) < 2:
        raise InputError(f"tracking needs at least two snapshots, got {len(raw)}")
    data = [_read_step(k, step) for k, step in enumerate(raw)]
    _validate(data)

    n_steps = len(data)
    lengths = [[len(c) for c in step["chains"]] for step in data]

    # Transitions: relations, events, continuations.
    departure = [[None] * len(step["chains"]) for step in data]
    arrival = [[None] * len(step["chains"]) for step in data]
    for k in range(len(data[0]["chains"])):
        arrival[0][k] = "initial"
    for k in range(len(data[-1]["chains"])):
        departure[-1][k] = "final"

    events = []
    continuations = []
    continued_from = []  # per transition: {chain_t1: chain_t}
    for t in range(n_steps - 1):
        chains_t, chains_t1 = data[t]["chains"], data[t + 1]["chains"]
        related = _related_pairs(chains_t, chains_t1, min_overlap)
        counts = {name: 0 for name in _CLASSES}
        contrib = {"from_ends": 0, "from_begins": 0, "from_splits": 0, "from_merges": 0, "from_rearranges": 0}
        pairs = []
        total = Fraction(0)
        unique = True
        for chains_from, chains_to in _components(len(chains_t), len(chains_t1), related):
            name = _classify(chains_from, chains_to, lengths[t], lengths[t + 1])
            counts[name] += 1
            p, q = len(chains_from), len(chains_to)
            if name == "ends":
                contrib["from_ends"] -= 1
            elif name == "begins":
                contrib["from_begins"] += 1
            elif name == "splits":
                contrib["from_splits"] += q - 1
            elif name == "merges":
                contrib["from_merges"] -= p - 1
            elif name == "rearranges":
                contrib["from_rearranges"] += q - p
            for a in chains_from:
                departure[t][a] = name
            for b in chains_to:
                arrival[t + 1][b] = name
            if p and q:
                best, matching, alone = _best_matchings(chains_from, related)
                pairs.extend(matching)
                total += best
                unique = unique and alone
        pairs.sort()
        n_from, n_to = len(chains_t), len(chains_t1)
        event = {
            "step_from": t,
            "label_from": data[t]["label"],
            "label_to": data[t + 1]["label"],
            "n_chains_from": n_from,
            "n_chains_to": n_to,
        }
        event.update(counts)
        event.update(contrib)
        event["change"] = n_to - n_from
        event["matching_rate"] = None if n_from == 0 else len(pairs) / n_from
        events.append(event)
        continuations.append({"pairs": [tuple(pair) for pair in pairs], "total_jaccard": float(total), "unique": unique})
        continued_from.append({b: a for (a, b) in pairs})

    # Tracks.
    track_of = [list(range(len(data[0]["chains"])))]
    next_track = len(data[0]["chains"])
    for t in range(1, n_steps):
        parents = continued_from[t - 1]
        tracks = []
        for b in range(len(data[t]["chains"])):
            if b in parents:
                tracks.append(track_of[t - 1][parents[b]])
            else:
                tracks.append(next_track)
                next_track += 1
        track_of.append(tracks)

    first = [None] * next_track
    last = [None] * next_track
    for t in range(n_steps):
        for track in track_of[t]:
            if first[track] is None:
                first[track] = t
            last[track] = t
    lifetimes = [
        {"first": first[k], "last": last[k], "lifetime": last[k] - first[k] + 1, "censored": last[k] == n_steps - 1}
        for k in range(next_track)
    ]

    initial = set(track_of[0])
    survival = []
    for t in range(n_steps):
        if not initial:
            survival.append(float("nan"))
            continue
        present = 0
        for track in initial:
            if first[track] <= t <= last[track]:
                present += 1
        survival.append(present / len(initial))

    # Rows.
    rows = []
    for t, step in enumerate(data):
        index_of = {i: n for n, i in enumerate(step["ids"])}
        for k, chain in enumerate(step["chains"]):
            cx, cy, cz, mean_sigma, orientation = _chain_geometry(chain, index_of, step["sigma3"], step["positions"])
            track = track_of[t][k]
            rows.append(
                {
                    "step": t,
                    "label": step["label"],
                    "chain": k,
                    "track": track,
                    "age": t - first[track],
                    "length": len(chain),
                    "arrival": arrival[t][k],
                    "departure": departure[t][k],
                    "centre_x": cx,
                    "centre_y": cy,
                    "centre_z": cz,
                    "mean_abs_sigma3": mean_sigma,
                    "orientation_deg": orientation,
                }
            )

    # Particle time in a chain.
    particle_steps = {i: 0 for i in sorted(data[0]["ids"])}
    for step in data:
        for chain in step["chains"]:
            for i in chain:
                particle_steps[i] += 1

    return {
        "rows": rows,
        "events": events,
        "continuations": continuations,
        "lifetimes": lifetimes,
        "survival": survival,
        "particle_steps": particle_steps,
    }
