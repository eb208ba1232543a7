/* The loops of Section V: each particle's links sorted best-first, then the walks (step 4). */

#include "_kernels.h"

/* ---- Section V: sort each particle's links best-first ------------------- */

/* Link k sorts before link j: backward side first, then larger |cos|, then smaller id. */
static inline int before(i64 k, i64 j, const int8_t *side, const double *cosine, const i64 *key)
{
    if (side[k] != side[j]) {
        return side[k] < side[j];
    }
    if (cosine[k] != cosine[j]) {
        return cosine[k] > cosine[j];
    }
    return key[k] < key[j];
}

/* Stable merge sort of order[0:count] by `before`; scratch holds count items. The numba kernel
 * does three stable NumPy sorts here (id, then -|cos|, then side): the same permutation, as both
 * are stable sorts by the one key (side, -|cos|, id) and the cosines of links are never NaN. */
static void merge_sort(i64 *order, i64 *scratch, Py_ssize_t count, const int8_t *side, const double *cosine,
                       const i64 *key)
{
    for (Py_ssize_t width = 1; width < count; width *= 2) {
        for (Py_ssize_t lo = 0; lo < count; lo += 2 * width) {
            const Py_ssize_t mid = lo + width < count ? lo + width : count;
            const Py_ssize_t hi = lo + 2 * width < count ? lo + 2 * width : count;
            Py_ssize_t a = lo, b = mid, out = lo;
            while (a < mid && b < hi) {
                /* take from the right run only when strictly before: stability */
                if (before(order[b], order[a], side, cosine, key)) {
                    scratch[out++] = order[b++];
                }
                else {
                    scratch[out++] = order[a++];
                }
            }
            while (a < mid) {
                scratch[out++] = order[a++];
            }
            while (b < hi) {
                scratch[out++] = order[b++];
            }
        }
        memcpy(order, scratch, (size_t)count * sizeof(i64));
    }
}

static void sort_links_loop(const i64 *start, const i64 *target, const double *cosine, const int8_t *side,
                            const int8_t *back_side, const i64 *ids, Py_ssize_t n, Py_ssize_t total, i64 *key,
                            i64 *order, i64 *scratch, i64 *out_target, double *out_cosine, int8_t *out_side,
                            int8_t *out_back_side, i64 *middle)
{
    for (Py_ssize_t k = 0; k < total; k++) {
        key[k] = ids[target[k]];
        order[k] = k;
    }
    for (Py_ssize_t p = 0; p < n; p++) {
        const i64 lo = start[p], hi = start[p + 1];
        if (hi - lo <= 32) {
            for (i64 a = lo + 1; a < hi; a++) { /* insertion sort: degrees are small */
                const i64 k = order[a];
                i64 b = a - 1;
                while (b >= lo && before(k, order[b], side, cosine, key)) {
                    order[b + 1] = order[b];
                    b -= 1;
                }
                order[b + 1] = k;
            }
        }
        else { /* a hub */
            merge_sort(order + lo, scratch, hi - lo, side, cosine, key);
        }
        middle[p] = hi;
        for (i64 a = lo; a < hi; a++) {
            if (side[order[a]] > 0) {
                middle[p] = a;
                break;
            }
        }
    }
    for (Py_ssize_t k = 0; k < total; k++) {
        const i64 o = order[k];
        out_target[k] = target[o];
        out_cosine[k] = cosine[o];
        out_side[k] = side[o];
        out_back_side[k] = back_side[o];
    }
}

static void run_sort_links(const Value *a, i64 *work, Result *result)
{
    (void)result;
    const Py_ssize_t total = a[7].size; /* work: key, order, merge scratch */
    sort_links_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, a[6].size, total, work,
                    work + total, work + 2 * total, a[8].data, a[9].data, a[10].data, a[11].data, a[12].data);
}

const Kernel forcechains_kernels_sort_links = {
    .name = "sort_links", .run = run_sort_links, .scratch = "3*total",
    .doc = "sort_links(start, target, cosine, side, back_side, ids, n, total,\n"
           "           out_target, out_cosine, out_side, out_back_side, middle)\n\n"
           "Each particle's links best-first per side into the output buffers, and `middle`.",
    .parameters = {{"start", INPUT, "n+1", I8}, {"target", INPUT, "total", I8}, {"cosine", INPUT, "total", F8},
                   {"side", INPUT, "total", I1}, {"back_side", INPUT, "total", I1}, {"ids", INPUT, "n", I8},
                   {"n", SIZE}, {"total", SIZE}, {"out_target", OUTPUT, "total", I8},
                   {"out_cosine", OUTPUT, "total", F8}, {"out_side", OUTPUT, "total", I1},
                   {"out_back_side", OUTPUT, "total", I1}, {"middle", OUTPUT, "n", I8}},
};

/* ---- Section V step 4: the walks ---------------------------------------- */

/* Append to `buffer` the particles walked from p, leaving p towards `side` (as `extend_walk`). */
static Py_ssize_t extend_walk(i64 p, int side, const i64 *start, const i64 *middle, const i64 *target,
                              const int8_t *back_side, const i64 *chain_id, i64 *stamp, i64 walk, i64 *free_link,
                              Py_ssize_t n, i64 *buffer, Py_ssize_t length)
{
    for (;;) {
        const Py_ssize_t s = side < 0 ? 0 : 1;
        const i64 hi = side < 0 ? middle[p] : start[p + 1];
        i64 k = free_link[s * n + p];
        while (k < hi && chain_id[target[k]] >= 0) {
            k += 1;
        }
        free_link[s * n + p] = k;
        i64 best = -1;
        while (k < hi) {
            const i64 q = target[k];
            if (chain_id[q] < 0 && stamp[q] != walk) {
                best = k;
                break;
            }
            k += 1;
        }
        if (best < 0) {
            return length;
        }
        const i64 q = target[best];
        stamp[q] = walk;
        buffer[length] = q;
        length += 1;
        p = q;
        side = -back_side[best];
    }
}

/* Returns the number of chains; *members_out the number of members. The work array holds 5n items. */
static i64 walk_loop(const i64 *start, const i64 *middle, const i64 *target, const int8_t *back_side,
                     const i64 *order, Py_ssize_t n, Py_ssize_t n_order, i64 min_length, i64 *chain_id, i64 *members,
                     i64 *offsets, i64 *work, i64 *members_out)
{
    i64 *stamp = work, *forward = work + n, *backward = work + 2 * n, *free_link = work + 3 * n;
    for (Py_ssize_t p = 0; p < n; p++) {
        chain_id[p] = -1;
        stamp[p] = -1;
        free_link[p] = start[p];
        free_link[n + p] = middle[p];
    }
    for (Py_ssize_t p = 0; p <= n; p++) {
        offsets[p] = 0;
    }
    i64 n_chains = 0, n_members = 0;
    for (Py_ssize_t walk = 0; walk < n_order; walk++) {
        const i64 a = order[walk];
        if (chain_id[a] >= 0 || start[a] == start[a + 1]) {
            continue;
        }
        stamp[a] = walk;
        const Py_ssize_t n_forward =
            extend_walk(a, 1, start, middle, target, back_side, chain_id, stamp, walk, free_link, n, forward, 0);
        const Py_ssize_t n_backward =
            extend_walk(a, -1, start, middle, target, back_side, chain_id, stamp, walk, free_link, n, backward, 0);
        if (n_forward + n_backward + 1 < min_length) {
            continue;
        }
        for (Py_ssize_t k = n_backward - 1; k >= 0; k--) {
            members[n_members++] = backward[k];
        }
        members[n_members++] = a;
        for (Py_ssize_t k = 0; k < n_forward; k++) {
            members[n_members++] = forward[k];
        }
        for (i64 k = offsets[n_chains]; k < n_members; k++) {
            chain_id[members[k]] = n_chains;
        }
        n_chains += 1;
        offsets[n_chains] = n_members;
    }
    *members_out = n_members;
    return n_chains;
}

static void run_walk(const Value *a, i64 *work, Result *result)
{
    i64 n_members;
    result->integers[0] = walk_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].size, a[6].size,
                                    a[8].integer, a[9].data, a[10].data, a[11].data, work, &n_members);
    result->integers[1] = n_members;
}

const Kernel forcechains_kernels_walk = {
    .name = "walk", .run = run_walk, .returns = RETURNS_TWO_INTS, .scratch = "5*n",
    .doc = "walk(start, middle, target, back_side, order, n, n_order, total, min_length, chain_id, members, offsets)\n"
           "    -> (n_chains, n_members)\n\n"
           "Section V step 4 for every start in `order`; links sorted by `sort_links`.",
    .parameters = {{"start", INPUT, "n+1", I8}, {"middle", INPUT, "n", I8}, {"target", INPUT, "total", I8},
                   {"back_side", INPUT, "total", I1}, {"order", INPUT, "n_order", I8}, {"n", SIZE},
                   {"n_order", SIZE}, {"total", SIZE}, {"min_length", INTEGER}, {"chain_id", OUTPUT, "n", I8},
                   {"members", OUTPUT, "n", I8}, {"offsets", OUTPUT, "n+1", I8}},
};

/* ---- the strong network's connected components --------------------------- */

/* The root of p, halving the path on the way (parent[p] := parent[parent[p]]). */
static i64 find_root(i64 *parent, i64 p)
{
    while (parent[p] != p) {
        parent[p] = parent[parent[p]];
        p = parent[p];
    }
    return p;
}

/* Union-find over the contacts whose two ends are strong; the smaller root always stays the root.
 * component[i]: -1 for a particle not strong, else its component, numbered 0, 1, ... in the order
 * of the lowest particle index of each. Returns the number of components. */
static i64 components_loop(const i64 *pairs, const uint8_t *strong, Py_ssize_t n, Py_ssize_t m, i64 *component,
                           i64 *work)
{
    i64 *parent = work, *label = work + n;
    for (Py_ssize_t i = 0; i < n; i++) {
        parent[i] = i;
        label[i] = -1;
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        const i64 a = pairs[2 * k], b = pairs[2 * k + 1];
        if (!strong[a] || !strong[b]) {
            continue;
        }
        const i64 ra = find_root(parent, a), rb = find_root(parent, b);
        if (ra < rb) {
            parent[rb] = ra;
        } else if (rb < ra) {
            parent[ra] = rb;
        }
    }
    i64 count = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (!strong[i]) {
            component[i] = -1;
            continue;
        }
        const i64 root = find_root(parent, i);
        if (label[root] < 0) {
            label[root] = count++;
        }
        component[i] = label[root];
    }
    return count;
}

static void run_components(const Value *a, i64 *work, Result *result)
{
    result->integers[0] = components_loop(a[0].data, a[1].data, a[2].size, a[3].size, a[4].data, work);
}

const Kernel forcechains_kernels_components = {
    .name = "components", .run = run_components, .returns = RETURNS_INT, .scratch = "2*n",
    .doc = "components(pairs, strong, n, m, component) -> count\n\n"
           "Connected components of the strong particles joined by their contacts (union-find).",
    .parameters = {{"pairs", INPUT, "2*m", I8}, {"strong", INPUT, "n", B1}, {"n", SIZE}, {"m", SIZE},
                   {"component", OUTPUT, "n", I8}},
};
