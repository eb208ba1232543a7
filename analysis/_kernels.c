/* Compiled loops of the fast path, built once at install (`pip install`, `make setup`).
 *
 * A line-for-line port of the numba kernels in `_kernels_numba.py`: the same
 * floating-point operations in the same order, so that the results are
 * identical bit for bit (`python -m analysis.kernels --check` compares them).
 * For that the build must not let the compiler reassociate or fuse
 * operations: no -ffast-math (refused below) and -ffp-contract=off (set by
 * setup.py); numba itself compiles without fast-math and without contraction.
 * `min`/`max` follow Python's (and numba's) rule, `max(a, b) = b if b > a else a`.
 *
 * The module only sees flat C-contiguous buffers (the buffer protocol; no
 * NumPy C API, so no NumPy headers at build time): the Python wrappers in
 * `kernels.py` check dtypes and layout, allocate the outputs and pass the
 * sizes; each function here checks that every buffer has the size those
 * sizes imply. The GIL is released inside the loops.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef __FAST_MATH__
#error "analysis/_kernels.c must not be compiled with -ffast-math: its results must equal the numba kernels bit for bit"
#endif
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

#define MAX_DIM 3

typedef int64_t i64;

static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }

/* Minimum image of one component on an axis of period `length` (0: not periodic). */
static inline double wrap(double value, double length)
{
    if (length > 0.0) {
        return value - length * rint(value / length);
    }
    return value;
}

/* sqrt(x^2 + y^2) without under- or overflow, as `_hypot` of the numba kernels. */
static inline double scaled_hypot(double x, double y)
{
    double scale = py_max(fabs(x), fabs(y));
    if (scale == 0.0) {
        return 0.0;
    }
    x = x / scale;
    y = y / scale;
    return scale * sqrt(x * x + y * y);
}

/* ---- buffers ------------------------------------------------------------ */

/* Check that a buffer holds exactly `count` items of `itemsize` bytes. */
static int check_size(const Py_buffer *view, const char *name, Py_ssize_t count, Py_ssize_t itemsize)
{
    if (view->len != count * itemsize || (view->itemsize != itemsize && view->len > 0)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items of %zd bytes, got a buffer of %zd bytes (item %zd)",
                     name, count, itemsize, view->len, view->itemsize);
        return -1;
    }
    return 0;
}

static void release(Py_buffer *views, int count)
{
    for (int k = 0; k < count; k++) {
        if (views[k].obj != NULL) {
            PyBuffer_Release(&views[k]);
        }
    }
}

/* Allocate `count` items of `size` bytes (at least one byte); NULL and MemoryError on failure. */
static void *allocate(Py_ssize_t count, size_t size)
{
    void *p = malloc(count > 0 ? (size_t)count * size : 1);
    if (p == NULL) {
        PyErr_NoMemory();
    }
    return p;
}

/* ---- eq. (1): particle stress -------------------------------------------- */

static void stress_sum_loop(const double *positions, const double *radii, const double *volumes, const i64 *pairs,
                            const double *forces, const double *points, int has_points, const i64 *wall_particles,
                            const double *wall_forces, const double *wall_points, const double *lengths, Py_ssize_t n,
                            Py_ssize_t d, Py_ssize_t m, Py_ssize_t n_wall, double *total)
{
    const Py_ssize_t dd = d * d;
    double arm_i[MAX_DIM], arm_j[MAX_DIM];
    for (Py_ssize_t c = 0; c < m; c++) {
        const i64 i = pairs[2 * c], j = pairs[2 * c + 1];
        if (has_points && !isnan(points[c * d])) {  /* a NaN row: this contact's point is not given */
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_i[a] = wrap(points[c * d + a] - positions[i * d + a], lengths[a]);
                arm_j[a] = wrap(points[c * d + a] - positions[j * d + a], lengths[a]);
            }
        }
        else {
            double dist2 = 0.0;
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_i[a] = wrap(positions[j * d + a] - positions[i * d + a], lengths[a]);
                dist2 += arm_i[a] * arm_i[a];
            }
            const double dist = sqrt(dist2);
            const double half_overlap = 0.5 * (radii[i] + radii[j] - dist);
            const double scale_i = (radii[i] - half_overlap) / dist;
            const double scale_j = -(radii[j] - half_overlap) / dist;
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_j[a] = arm_i[a] * scale_j;
                arm_i[a] = arm_i[a] * scale_i;
            }
        }
        for (Py_ssize_t a = 0; a < d; a++) {
            const double force = forces[c * d + a];
            for (Py_ssize_t b = 0; b < d; b++) {
                total[i * dd + a * d + b] += force * arm_i[b];
                total[j * dd + a * d + b] -= force * arm_j[b];
            }
        }
    }
    for (Py_ssize_t k = 0; k < n_wall; k++) {
        const i64 p = wall_particles[k];
        for (Py_ssize_t b = 0; b < d; b++) {
            arm_i[b] = wrap(wall_points[k * d + b] - positions[p * d + b], lengths[b]);
        }
        for (Py_ssize_t a = 0; a < d; a++) {
            const double force = wall_forces[k * d + a];
            for (Py_ssize_t b = 0; b < d; b++) {
                total[p * dd + a * d + b] += force * arm_i[b];
            }
        }
    }
    for (Py_ssize_t p = 0; p < n; p++) {
        double *sigma = total + p * dd;
        for (Py_ssize_t a = 0; a < d; a++) {
            sigma[a * d + a] /= volumes[p];
            for (Py_ssize_t b = a + 1; b < d; b++) {
                const double symmetric = 0.5 * (sigma[a * d + b] + sigma[b * d + a]) / volumes[p];
                sigma[a * d + b] = symmetric;
                sigma[b * d + a] = symmetric;
            }
        }
    }
}

PyDoc_STRVAR(stress_sum_doc,
             "stress_sum(positions, radii, volumes, pairs, forces, points, has_points, wall_particles, wall_forces,\n"
             "           wall_points, lengths, n, d, m, k, total)\n\n"
             "Eq. (1) into `total` (n * d * d float64, zeroed by the caller).");

static PyObject *py_stress_sum(PyObject *self, PyObject *args)
{
    Py_buffer v[12] = {{0}};
    int has_points;
    Py_ssize_t n, d, m, k;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*py*y*y*y*nnnnw*", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                          &has_points, &v[6], &v[7], &v[8], &v[9], &n, &d, &m, &k, &v[10])) {
        release(v, 12);
        return NULL;
    }
    const Py_ssize_t n_points = has_points ? m : 0;
    if (d < 1 || d > MAX_DIM) {
        PyErr_Format(PyExc_ValueError, "stress_sum: dimension must be 1 to %d, got %zd", MAX_DIM, d);
    }
    else if (check_size(&v[0], "positions", n * d, 8) == 0 && check_size(&v[1], "radii", n, 8) == 0
             && check_size(&v[2], "volumes", n, 8) == 0 && check_size(&v[3], "pairs", 2 * m, 8) == 0
             && check_size(&v[4], "forces", m * d, 8) == 0 && check_size(&v[5], "points", n_points * d, 8) == 0
             && check_size(&v[6], "wall_particles", k, 8) == 0 && check_size(&v[7], "wall_forces", k * d, 8) == 0
             && check_size(&v[8], "wall_points", k * d, 8) == 0 && check_size(&v[9], "lengths", d, 8) == 0
             && check_size(&v[10], "total", n * d * d, 8) == 0) {
        Py_BEGIN_ALLOW_THREADS
        stress_sum_loop(v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, has_points, v[6].buf, v[7].buf,
                        v[8].buf, v[9].buf, n, d, m, k, v[10].buf);
        Py_END_ALLOW_THREADS
        release(v, 12);
        Py_RETURN_NONE;
    }
    release(v, 12);
    return NULL;
}

/* ---- eqs. (2)-(4): principal stresses in 2D ---------------------------- */

static void principal_2d_loop(const double *sigma, Py_ssize_t n, double isotropic_tol, double axis_zero_tol,
                              double *sigma1, double *sigma3, double *direction, uint8_t *defined)
{
    for (Py_ssize_t p = 0; p < n; p++) {
        const double s11 = sigma[4 * p], s33 = sigma[4 * p + 3], s13 = sigma[4 * p + 1];
        const double mean = 0.5 * (s11 + s33);
        const double radius = scaled_hypot(0.5 * (s11 - s33), s13);
        sigma1[p] = mean + radius;
        sigma3[p] = mean - radius;
        defined[p] = (sigma1[p] - sigma3[p]) > isotropic_tol * py_max(fabs(sigma1[p]), fabs(sigma3[p]));
        if (!defined[p]) {
            direction[2 * p] = NAN;
            direction[2 * p + 1] = NAN;
            continue;
        }
        /* Eigenvector of sigma3 in the form without cancellation. */
        const double half = 0.5 * (s11 - s33);
        double vx, vy;
        if (half >= 0.0) {
            vx = s13;
            vy = -(half + radius);
        }
        else {
            vx = half - radius;
            vy = s13;
        }
        const double norm = scaled_hypot(vx, vy);
        vx = vx / norm;
        vy = vy / norm;
        if (vx < -axis_zero_tol || (fabs(vx) <= axis_zero_tol && vy < 0.0)) {
            vx = -vx;
            vy = -vy;
        }
        direction[2 * p] = vx + 0.0; /* + 0.0 turns -0.0 into 0.0 */
        direction[2 * p + 1] = vy + 0.0;
    }
}

PyDoc_STRVAR(principal_2d_doc,
             "principal_2d(sigma, n, isotropic_tol, axis_zero_tol, sigma1, sigma3, direction, defined)\n\n"
             "Eqs. (2)-(4) per particle into the four output buffers.");

static PyObject *py_principal_2d(PyObject *self, PyObject *args)
{
    Py_buffer v[5] = {{0}};
    Py_ssize_t n;
    double isotropic_tol, axis_zero_tol;
    if (!PyArg_ParseTuple(args, "y*nddw*w*w*w*", &v[0], &n, &isotropic_tol, &axis_zero_tol, &v[1], &v[2], &v[3],
                          &v[4])) {
        release(v, 5);
        return NULL;
    }
    if (check_size(&v[0], "sigma", 4 * n, 8) == 0 && check_size(&v[1], "sigma1", n, 8) == 0
        && check_size(&v[2], "sigma3", n, 8) == 0 && check_size(&v[3], "direction", 2 * n, 8) == 0
        && check_size(&v[4], "defined", n, 1) == 0) {
        Py_BEGIN_ALLOW_THREADS
        principal_2d_loop(v[0].buf, n, isotropic_tol, axis_zero_tol, v[1].buf, v[2].buf, v[3].buf, v[4].buf);
        Py_END_ALLOW_THREADS
        release(v, 5);
        Py_RETURN_NONE;
    }
    release(v, 5);
    return NULL;
}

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

PyDoc_STRVAR(exact_sum_doc, "exact_sum(values, n) -> float\n\nCorrectly rounded sum of n float64 values.");

static PyObject *py_exact_sum(PyObject *self, PyObject *args)
{
    Py_buffer v[1] = {{0}};
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*n", &v[0], &n)) {
        release(v, 1);
        return NULL;
    }
    if (check_size(&v[0], "values", n, 8) < 0) {
        release(v, 1);
        return NULL;
    }
    double total;
    Py_BEGIN_ALLOW_THREADS
    total = exact_sum_loop(v[0].buf, n);
    Py_END_ALLOW_THREADS
    release(v, 1);
    return PyFloat_FromDouble(total);
}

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

PyDoc_STRVAR(link_mark_doc,
             "link_mark(positions, pairs, direction, candidate, cos_alpha, lengths, n, d, m,\n"
             "          linked, cos_a, cos_b, side_a, side_b, degree) -> int\n\n"
             "Pass 1 of `link_contacts`; returns the number of links.");

static PyObject *py_link_mark(PyObject *self, PyObject *args)
{
    Py_buffer v[11] = {{0}};
    double cos_alpha;
    Py_ssize_t n, d, m;
    if (!PyArg_ParseTuple(args, "y*y*y*y*dy*nnnw*w*w*w*w*w*", &v[0], &v[1], &v[2], &v[3], &cos_alpha, &v[4], &n,
                          &d, &m, &v[5], &v[6], &v[7], &v[8], &v[9], &v[10])) {
        release(v, 11);
        return NULL;
    }
    if (d < 1 || d > MAX_DIM) {
        PyErr_Format(PyExc_ValueError, "link_mark: dimension must be 1 to %d, got %zd", MAX_DIM, d);
    }
    else if (check_size(&v[0], "positions", n * d, 8) == 0 && check_size(&v[1], "pairs", 2 * m, 8) == 0
             && check_size(&v[2], "direction", n * d, 8) == 0 && check_size(&v[3], "candidate", n, 1) == 0
             && check_size(&v[4], "lengths", d, 8) == 0 && check_size(&v[5], "linked", m, 1) == 0
             && check_size(&v[6], "cos_a", m, 8) == 0 && check_size(&v[7], "cos_b", m, 8) == 0
             && check_size(&v[8], "side_a", m, 1) == 0 && check_size(&v[9], "side_b", m, 1) == 0
             && check_size(&v[10], "degree", n + 1, 8) == 0) {
        i64 count;
        Py_BEGIN_ALLOW_THREADS
        count = link_mark_loop(v[0].buf, v[1].buf, v[2].buf, v[3].buf, cos_alpha, v[4].buf, d, m, v[5].buf,
                               v[6].buf, v[7].buf, v[8].buf, v[9].buf, v[10].buf);
        Py_END_ALLOW_THREADS
        release(v, 11);
        return PyLong_FromLongLong(count);
    }
    release(v, 11);
    return NULL;
}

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

PyDoc_STRVAR(link_fill_doc,
             "link_fill(pairs, linked, cos_a, cos_b, side_a, side_b, start, n, m, total,\n"
             "          target, cosine, side, back_side)\n\n"
             "Pass 2 of `link_contacts`: the CSR arrays of `total` entries.");

static PyObject *py_link_fill(PyObject *self, PyObject *args)
{
    Py_buffer v[11] = {{0}};
    Py_ssize_t n, m, total;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*nnnw*w*w*w*", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &n,
                          &m, &total, &v[7], &v[8], &v[9], &v[10])) {
        release(v, 11);
        return NULL;
    }
    if (check_size(&v[0], "pairs", 2 * m, 8) == 0 && check_size(&v[1], "linked", m, 1) == 0
        && check_size(&v[2], "cos_a", m, 8) == 0 && check_size(&v[3], "cos_b", m, 8) == 0
        && check_size(&v[4], "side_a", m, 1) == 0 && check_size(&v[5], "side_b", m, 1) == 0
        && check_size(&v[6], "start", n + 1, 8) == 0 && check_size(&v[7], "target", total, 8) == 0
        && check_size(&v[8], "cosine", total, 8) == 0 && check_size(&v[9], "side", total, 1) == 0
        && check_size(&v[10], "back_side", total, 1) == 0) {
        const i64 *start = v[6].buf;
        if (start[n] != total) {
            PyErr_Format(PyExc_ValueError, "link_fill: start[n] = %lld, expected %zd", (long long)start[n], total);
        }
        else {
            i64 *fill = allocate(n, sizeof(i64));
            if (fill != NULL) {
                Py_BEGIN_ALLOW_THREADS
                link_fill_loop(v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, start, n, m, fill,
                               v[7].buf, v[8].buf, v[9].buf, v[10].buf);
                Py_END_ALLOW_THREADS
                free(fill);
                release(v, 11);
                Py_RETURN_NONE;
            }
        }
    }
    release(v, 11);
    return NULL;
}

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

PyDoc_STRVAR(sort_links_doc,
             "sort_links(start, target, cosine, side, back_side, ids, n, total,\n"
             "           out_target, out_cosine, out_side, out_back_side, middle)\n\n"
             "Each particle's links best-first per side into the output buffers, and `middle`.");

static PyObject *py_sort_links(PyObject *self, PyObject *args)
{
    Py_buffer v[11] = {{0}};
    Py_ssize_t n, total;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*nnw*w*w*w*w*", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &n, &total,
                          &v[6], &v[7], &v[8], &v[9], &v[10])) {
        release(v, 11);
        return NULL;
    }
    if (check_size(&v[0], "start", n + 1, 8) == 0 && check_size(&v[1], "target", total, 8) == 0
        && check_size(&v[2], "cosine", total, 8) == 0 && check_size(&v[3], "side", total, 1) == 0
        && check_size(&v[4], "back_side", total, 1) == 0 && check_size(&v[5], "ids", n, 8) == 0
        && check_size(&v[6], "out_target", total, 8) == 0 && check_size(&v[7], "out_cosine", total, 8) == 0
        && check_size(&v[8], "out_side", total, 1) == 0 && check_size(&v[9], "out_back_side", total, 1) == 0
        && check_size(&v[10], "middle", n, 8) == 0) {
        i64 *work = allocate(3 * total, sizeof(i64)); /* key, order, merge scratch */
        if (work != NULL) {
            Py_BEGIN_ALLOW_THREADS
            sort_links_loop(v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, n, total, work, work + total,
                            work + 2 * total, v[6].buf, v[7].buf, v[8].buf, v[9].buf, v[10].buf);
            Py_END_ALLOW_THREADS
            free(work);
            release(v, 11);
            Py_RETURN_NONE;
        }
    }
    release(v, 11);
    return NULL;
}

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

PyDoc_STRVAR(walk_doc,
             "walk(start, middle, target, back_side, order, n, n_order, total, min_length, chain_id, members, offsets)\n"
             "    -> (n_chains, n_members)\n\n"
             "Section V step 4 for every start in `order`; links sorted by `sort_links`.");

static PyObject *py_walk(PyObject *self, PyObject *args)
{
    Py_buffer v[8] = {{0}};
    Py_ssize_t n, n_order, total;
    long long min_length;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*nnnLw*w*w*", &v[0], &v[1], &v[2], &v[3], &v[4], &n, &n_order, &total,
                          &min_length, &v[5], &v[6], &v[7])) {
        release(v, 8);
        return NULL;
    }
    if (check_size(&v[0], "start", n + 1, 8) == 0 && check_size(&v[1], "middle", n, 8) == 0
        && check_size(&v[2], "target", total, 8) == 0 && check_size(&v[3], "back_side", total, 1) == 0
        && check_size(&v[4], "order", n_order, 8) == 0 && check_size(&v[5], "chain_id", n, 8) == 0
        && check_size(&v[6], "members", n, 8) == 0 && check_size(&v[7], "offsets", n + 1, 8) == 0) {
        i64 *work = allocate(5 * n, sizeof(i64));
        if (work != NULL) {
            i64 n_chains, n_members;
            Py_BEGIN_ALLOW_THREADS
            n_chains = walk_loop(v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, n, n_order, min_length, v[5].buf,
                                 v[6].buf, v[7].buf, work, &n_members);
            Py_END_ALLOW_THREADS
            free(work);
            release(v, 8);
            return Py_BuildValue("LL", (long long)n_chains, (long long)n_members);
        }
    }
    release(v, 8);
    return NULL;
}

/* ---- module --------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"stress_sum", py_stress_sum, METH_VARARGS, stress_sum_doc},
    {"principal_2d", py_principal_2d, METH_VARARGS, principal_2d_doc},
    {"exact_sum", py_exact_sum, METH_VARARGS, exact_sum_doc},
    {"link_mark", py_link_mark, METH_VARARGS, link_mark_doc},
    {"link_fill", py_link_fill, METH_VARARGS, link_fill_doc},
    {"sort_links", py_sort_links, METH_VARARGS, sort_links_doc},
    {"walk", py_walk, METH_VARARGS, walk_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "analysis._kernels",
    "The fast path's loops, compiled at install: a bit-identical port of analysis/_kernels_numba.py.", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
