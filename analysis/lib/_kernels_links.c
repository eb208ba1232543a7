/* The loops of eqs. (5)-(7): the correctly rounded sum (the mean |sigma3| of eq. (5)), then the
 * links of eqs. (6)-(7) in two passes.
 */

#include "_kernels.h"

/* ---- correctly rounded sum (Shewchuk, as math.fsum) -------------------- */

/* The partials do not overlap, so there are at most as many as binary exponents (2098), plus one. */
#define MAX_PARTIALS 2112

static double exact_sum_loop(const double *values, Py_ssize_t n)
{
    double partials[MAX_PARTIALS];
    Py_ssize_t count = 0;
    for (Py_ssize_t v = 0; v < n; v++) {
        double x = values[v];
        Py_ssize_t i = 0;
        for (Py_ssize_t k = 0; k < count; k++) {
            double y = partials[k];
            if (fabs(x) < fabs(y)) {
                const double t = x;
                x = y;
                y = t;
            }
            const double hi = x + y;
            const double lo = y - (hi - x);
            if (lo != 0.0) {
                partials[i] = lo;
                i += 1;
            }
            x = hi;
        }
        partials[i] = x;
        count = i + 1;
    }
    if (count == 0) {
        return 0.0;
    }
    count -= 1;
    double hi = partials[count];
    double lo = 0.0;
    while (count > 0) {
        const double x = hi;
        count -= 1;
        const double y = partials[count];
        hi = x + y;
        const double yr = hi - x;
        lo = y - yr;
        if (lo != 0.0) {
            break;
        }
    }
    if (count > 0 && ((lo < 0.0 && partials[count - 1] < 0.0) || (lo > 0.0 && partials[count - 1] > 0.0))) {
        const double y = lo * 2.0;
        const double x = hi + y;
        const double yr = x - hi;
        if (y == yr) {
            hi = x;
        }
    }
    return hi;
}

static void run_exact_sum(const Value *a, i64 *scratch, Result *result)
{
    (void)scratch;
    result->real = exact_sum_loop(a[0].data, a[1].size);
}

const Kernel forcechains_kernels_exact_sum = {
    .name = "exact_sum", .run = run_exact_sum, .returns = RETURNS_FLOAT,
    .doc = "exact_sum(values, n) -> float\n\nCorrectly rounded sum of n float64 values.",
    .parameters = {{"values", INPUT, "n", F8}, {"n", SIZE}},
};

/* ---- eqs. (6)-(7): links, in two passes -------------------------------- */

/* Pass 1: which contacts link, their cosines and sides, and the degree of each particle
 * (degree[0] = 0, degree[p + 1] = links of p; zeroed by the caller). Returns the number of links. */
static i64 link_mark_loop(const double *positions, const i64 *pairs, const double *direction,
                          const uint8_t *candidate, double cos_alpha, const double *lengths, Py_ssize_t d,
                          Py_ssize_t m, uint8_t *linked, double *cos_a, double *cos_b, int8_t *side_a,
                          int8_t *side_b, i64 *degree)
{
    double branch[MAX_DIM];
    i64 count = 0;
    for (Py_ssize_t c = 0; c < m; c++) {
        const i64 a = pairs[2 * c], b = pairs[2 * c + 1];
        linked[c] = 0;
        if (!(candidate[a] && candidate[b])) {
            continue;
        }
        double length2 = 0.0, dot_a = 0.0, dot_b = 0.0;
        for (Py_ssize_t k = 0; k < d; k++) {
            branch[k] = wrap(positions[b * d + k] - positions[a * d + k], lengths[k]);
            length2 += branch[k] * branch[k];
            dot_a += branch[k] * direction[a * d + k];
            dot_b += branch[k] * direction[b * d + k];
        }
        const double length = sqrt(length2);
        const double ca = py_min(fabs(dot_a) / length, 1.0);
        const double cb = py_min(fabs(dot_b) / length, 1.0);
        if (ca > cos_alpha && cb > cos_alpha) {
            linked[c] = 1;
            cos_a[c] = ca;
            cos_b[c] = cb;
            side_a[c] = dot_a > 0.0 ? 1 : -1;
            side_b[c] = dot_b > 0.0 ? -1 : 1; /* l_BA . v_B = -(l_AB . v_B) */
            degree[a + 1] += 1;
            degree[b + 1] += 1;
            count += 1;
        }
    }
    return count;
}

static void run_link_mark(const Value *a, i64 *scratch, Result *result)
{
    (void)scratch;
    result->integers[0] = link_mark_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].real, a[5].data, a[7].size,
                                         a[8].size, a[9].data, a[10].data, a[11].data, a[12].data, a[13].data,
                                         a[14].data);
}

const Kernel forcechains_kernels_link_mark = {
    .name = "link_mark", .run = run_link_mark, .returns = RETURNS_INT,
    .doc = "link_mark(positions, pairs, direction, candidate, cos_alpha, lengths, n, d, m,\n"
           "          linked, cos_a, cos_b, side_a, side_b, degree) -> int\n\n"
           "Pass 1 of `link_contacts`; returns the number of links.",
    .parameters = {{"positions", INPUT, "n*d", F8}, {"pairs", INPUT, "2*m", I8}, {"direction", INPUT, "n*d", F8},
                   {"candidate", INPUT, "n", B1}, {"cos_alpha", REAL}, {"lengths", INPUT, "d", F8}, {"n", SIZE},
                   {"d", DIMENSION}, {"m", SIZE}, {"linked", OUTPUT, "m", B1}, {"cos_a", OUTPUT, "m", F8},
                   {"cos_b", OUTPUT, "m", F8}, {"side_a", OUTPUT, "m", I1}, {"side_b", OUTPUT, "m", I1},
                   {"degree", OUTPUT, "n+1", I8}},
};

/* Pass 2: each link both ways, as CSR by source (start = cumsum(degree)); fill is scratch (n). */
static void link_fill_loop(const i64 *pairs, const uint8_t *linked, const double *cos_a, const double *cos_b,
                           const int8_t *side_a, const int8_t *side_b, const i64 *start, Py_ssize_t n, Py_ssize_t m,
                           i64 *fill, i64 *target, double *cosine, int8_t *side, int8_t *back_side)
{
    memcpy(fill, start, (size_t)n * sizeof(i64));
    for (Py_ssize_t c = 0; c < m; c++) {
        if (!linked[c]) {
            continue;
        }
        const i64 a = pairs[2 * c], b = pairs[2 * c + 1];
        i64 k = fill[a];
        target[k] = b;
        cosine[k] = cos_a[c];
        side[k] = side_a[c];
        back_side[k] = side_b[c];
        fill[a] += 1;
        k = fill[b];
        target[k] = a;
        cosine[k] = cos_b[c];
        side[k] = side_b[c];
        back_side[k] = side_a[c];
        fill[b] += 1;
    }
}

/* The outputs hold start[n] entries: it must be `total`. */
static int check_link_fill(const Kernel *kernel, const Value *a)
{
    const i64 *start = a[6].data;
    const Py_ssize_t n = a[7].size, total = a[9].size;
    if (start[n] != total) {
        PyErr_Format(PyExc_ValueError, "%s: start[n] = %lld, expected %zd", kernel->name, (long long)start[n], total);
        return -1;
    }
    return 0;
}

static void run_link_fill(const Value *a, i64 *fill, Result *result)
{
    (void)result;
    link_fill_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, a[6].data, a[7].size, a[8].size,
                   fill, a[10].data, a[11].data, a[12].data, a[13].data);
}

const Kernel forcechains_kernels_link_fill = {
    .name = "link_fill", .run = run_link_fill, .check = check_link_fill, .scratch = "n", /* fill */
    .doc = "link_fill(pairs, linked, cos_a, cos_b, side_a, side_b, start, n, m, total,\n"
           "          target, cosine, side, back_side)\n\n"
           "Pass 2 of `link_contacts`: the CSR arrays of `total` entries.",
    .parameters = {{"pairs", INPUT, "2*m", I8}, {"linked", INPUT, "m", B1}, {"cos_a", INPUT, "m", F8},
                   {"cos_b", INPUT, "m", F8}, {"side_a", INPUT, "m", I1}, {"side_b", INPUT, "m", I1},
                   {"start", INPUT, "n+1", I8}, {"n", SIZE}, {"m", SIZE}, {"total", SIZE},
                   {"target", OUTPUT, "total", I8}, {"cosine", OUTPUT, "total", F8}, {"side", OUTPUT, "total", I1},
                   {"back_side", OUTPUT, "total", I1}},
};
