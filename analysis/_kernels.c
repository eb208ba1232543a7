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
 * sizes. Each kernel's table (`Kernel`, after its loop) names its arguments
 * and the size each buffer must have in terms of those sizes; one wrapper
 * (`call`) reads them, checks every buffer, runs the loop without the GIL
 * and releases the buffers.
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

/* Allocate `count` items of `size` bytes (at least one byte); NULL and MemoryError on failure. */
static void *allocate(Py_ssize_t count, size_t size)
{
    void *p = malloc(count > 0 ? (size_t)count * size : 1);
    if (p == NULL) {
        PyErr_NoMemory();
    }
    return p;
}

/* ---- calls from Python: one table-driven wrapper ------------------------ */

/* The kinds of the positional arguments kernels.py passes, each read as its PyArg_Parse unit says. */
typedef enum {
    INPUT,     /* a read-only C-contiguous buffer (y*) */
    OUTPUT,    /* a writable C-contiguous buffer (w*) */
    SIZE,      /* a Py_ssize_t (n) */
    DIMENSION, /* a SIZE from 1 to MAX_DIM */
    FLAG,      /* a bool (p), held as a size of 0 or 1 */
    REAL,      /* a double (d) */
    INTEGER,   /* a long long (L) */
} Kind;

/* Bytes per item of a buffer, named as the NumPy dtypes kernels.py allocates. */
enum { B1 = 1, I1 = 1, I8 = 8, F8 = 8 };

/* A buffer's `count` is its number of items: a sum of products of integers and the names of the
 * kernel's SIZE, DIMENSION and FLAG parameters ("n*d", "2*m", "n+1"). */
typedef struct {
    const char *name;
    Kind kind;
    const char *count;
    Py_ssize_t itemsize;
} Parameter;

typedef struct {
    Py_buffer buffer;  /* INPUT, OUTPUT */
    void *data;        /* INPUT, OUTPUT: buffer.buf */
    Py_ssize_t size;   /* SIZE, DIMENSION, FLAG */
    double real;       /* REAL */
    long long integer; /* INTEGER */
} Value;

/* What a loop hands back, and what Python gets: None, a float, an int or a tuple of two ints. */
typedef struct {
    double real;
    long long integers[2];
} Result;
typedef enum { RETURNS_NONE, RETURNS_FLOAT, RETURNS_INT, RETURNS_TWO_INTS } Returns;

#define MAX_PARAMETERS 16

typedef struct Kernel {
    const char *name;
    const char *doc;
    Parameter parameters[MAX_PARAMETERS + 1]; /* in the order of the Python call, up to a NULL name */
    const char *scratch;                      /* a count of int64 work items for the loop; NULL: none */
    int (*check)(const struct Kernel *kernel, const Value *values); /* after the sizes, -1 raising; or NULL */
    void (*run)(const Value *values, i64 *scratch, Result *result); /* the loop, called without the GIL */
    Returns returns;
} Kernel;

/* `count` evaluated for this call's values; -1 with SystemError where it names no size of the kernel. */
static int count_items(const Kernel *kernel, const Value *values, const char *count, Py_ssize_t *items)
{
    Py_ssize_t sum = 0, product = 1;
    for (const char *term = count;; term++) {
        const size_t length = strcspn(term, "*+");
        int k = 0;
        if (term[0] >= '0' && term[0] <= '9') {
            product *= (Py_ssize_t)strtoll(term, NULL, 10);
        }
        else {
            const Parameter *p = kernel->parameters;
            while (p[k].name != NULL && !(strncmp(p[k].name, term, length) == 0 && p[k].name[length] == '\0')) {
                k++;
            }
            if (p[k].name == NULL || !(p[k].kind == SIZE || p[k].kind == DIMENSION || p[k].kind == FLAG)) {
                PyErr_Format(PyExc_SystemError, "%s: the count %s names no size", kernel->name, count);
                return -1;
            }
            product *= values[k].size;
        }
        term += length;
        if (*term != '*') {
            sum += product;
            product = 1;
        }
        if (*term == '\0') {
            *items = sum;
            return 0;
        }
    }
}

/* Read one argument as its parameter's kind says; 0 with an exception where it is not of that kind. */
static int parse_value(PyObject *argument, Kind kind, Value *value)
{
    int flag;
    switch (kind) {
    case INPUT:
    case OUTPUT:
        if (!PyArg_Parse(argument, kind == INPUT ? "y*" : "w*", &value->buffer)) {
            return 0;
        }
        value->data = value->buffer.buf;
        return 1;
    case FLAG:
        if (!PyArg_Parse(argument, "p", &flag)) {
            return 0;
        }
        value->size = flag;
        return 1;
    case SIZE:
    case DIMENSION:
        return PyArg_Parse(argument, "n", &value->size);
    case REAL:
        return PyArg_Parse(argument, "d", &value->real);
    case INTEGER:
        return PyArg_Parse(argument, "L", &value->integer);
    }
    return 0;
}

/* The dimensions, then every buffer's size, then the kernel's own check; -1 with an exception. */
static int check_values(const Kernel *kernel, const Value *values)
{
    const Parameter *p = kernel->parameters;
    for (int k = 0; p[k].name != NULL; k++) {
        if (p[k].kind == DIMENSION && (values[k].size < 1 || values[k].size > MAX_DIM)) {
            PyErr_Format(PyExc_ValueError, "%s: dimension must be 1 to %d, got %zd", kernel->name, MAX_DIM,
                         values[k].size);
            return -1;
        }
    }
    for (int k = 0; p[k].name != NULL; k++) {
        Py_ssize_t items;
        if ((p[k].kind == INPUT || p[k].kind == OUTPUT)
            && (count_items(kernel, values, p[k].count, &items) < 0
                || check_size(&values[k].buffer, p[k].name, items, p[k].itemsize) < 0)) {
            return -1;
        }
    }
    return kernel->check == NULL ? 0 : kernel->check(kernel, values);
}

/* The loop of checked values, on its scratch and without the GIL; its result as a Python object. */
static PyObject *run_loop(const Kernel *kernel, const Value *values)
{
    Py_ssize_t items = 0;
    if (kernel->scratch != NULL && count_items(kernel, values, kernel->scratch, &items) < 0) {
        return NULL;
    }
    i64 *scratch = allocate(items, sizeof(i64)); /* one byte where the loop needs none */
    if (scratch == NULL) {
        return NULL;
    }
    Result result = {0};
    Py_BEGIN_ALLOW_THREADS
    kernel->run(values, scratch, &result);
    Py_END_ALLOW_THREADS
    free(scratch);
    switch (kernel->returns) {
    case RETURNS_FLOAT:
        return PyFloat_FromDouble(result.real);
    case RETURNS_INT:
        return PyLong_FromLongLong(result.integers[0]);
    case RETURNS_TWO_INTS:
        return Py_BuildValue("LL", result.integers[0], result.integers[1]);
    case RETURNS_NONE:
        break;
    }
    Py_RETURN_NONE;
}

/* `kernel` called with the positional `args` of Python: read, checked, run; the buffers released on every exit. */
static PyObject *call(const Kernel *kernel, PyObject *args)
{
    const Parameter *p = kernel->parameters;
    int expected = 0, parsed = 0;
    while (p[expected].name != NULL) {
        expected++;
    }
    if (PyTuple_GET_SIZE(args) != expected) {
        return PyErr_Format(PyExc_TypeError, "%s() takes exactly %d arguments (%zd given)", kernel->name, expected,
                            PyTuple_GET_SIZE(args));
    }
    Value values[MAX_PARAMETERS];
    while (parsed < expected && parse_value(PyTuple_GET_ITEM(args, parsed), p[parsed].kind, &values[parsed])) {
        parsed++;
    }
    PyObject *result = parsed == expected && check_values(kernel, values) == 0 ? run_loop(kernel, values) : NULL;
    for (int k = 0; k < parsed; k++) {
        if (p[k].kind == INPUT || p[k].kind == OUTPUT) {
            PyBuffer_Release(&values[k].buffer);
        }
    }
    return result;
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

static void run_stress_sum(const Value *a, i64 *scratch, Result *result)
{
    stress_sum_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, (int)a[6].size, a[7].data,
                    a[8].data, a[9].data, a[10].data, a[11].size, a[12].size, a[13].size, a[14].size, a[15].data);
}

static const Kernel STRESS_SUM = {
    .name = "stress_sum", .run = run_stress_sum,
    .doc = "stress_sum(positions, radii, volumes, pairs, forces, points, has_points, wall_particles, wall_forces,\n"
           "           wall_points, lengths, n, d, m, k, total)\n\n"
           "Eq. (1) into `total` (n * d * d float64, zeroed by the caller).",
    .parameters = {{"positions", INPUT, "n*d", F8}, {"radii", INPUT, "n", F8}, {"volumes", INPUT, "n", F8},
                   {"pairs", INPUT, "2*m", I8}, {"forces", INPUT, "m*d", F8},
                   {"points", INPUT, "has_points*m*d", F8}, /* empty without has_points */
                   {"has_points", FLAG}, {"wall_particles", INPUT, "k", I8}, {"wall_forces", INPUT, "k*d", F8},
                   {"wall_points", INPUT, "k*d", F8}, {"lengths", INPUT, "d", F8}, {"n", SIZE}, {"d", DIMENSION},
                   {"m", SIZE}, {"k", SIZE}, {"total", OUTPUT, "n*d*d", F8}},
};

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

static void run_principal_2d(const Value *a, i64 *scratch, Result *result)
{
    principal_2d_loop(a[0].data, a[1].size, a[2].real, a[3].real, a[4].data, a[5].data, a[6].data, a[7].data);
}

static const Kernel PRINCIPAL_2D = {
    .name = "principal_2d", .run = run_principal_2d,
    .doc = "principal_2d(sigma, n, isotropic_tol, axis_zero_tol, sigma1, sigma3, direction, defined)\n\n"
           "Eqs. (2)-(4) per particle into the four output buffers.",
    .parameters = {{"sigma", INPUT, "4*n", F8}, {"n", SIZE}, {"isotropic_tol", REAL}, {"axis_zero_tol", REAL},
                   {"sigma1", OUTPUT, "n", F8}, {"sigma3", OUTPUT, "n", F8}, {"direction", OUTPUT, "2*n", F8},
                   {"defined", OUTPUT, "n", B1}},
};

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
    result->real = exact_sum_loop(a[0].data, a[1].size);
}

static const Kernel EXACT_SUM = {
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
    result->integers[0] = link_mark_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].real, a[5].data, a[7].size,
                                         a[8].size, a[9].data, a[10].data, a[11].data, a[12].data, a[13].data,
                                         a[14].data);
}

static const Kernel LINK_MARK = {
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
    link_fill_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, a[6].data, a[7].size, a[8].size,
                   fill, a[10].data, a[11].data, a[12].data, a[13].data);
}

static const Kernel LINK_FILL = {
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
    const Py_ssize_t total = a[7].size; /* work: key, order, merge scratch */
    sort_links_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, a[6].size, total, work,
                    work + total, work + 2 * total, a[8].data, a[9].data, a[10].data, a[11].data, a[12].data);
}

static const Kernel SORT_LINKS = {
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

static const Kernel WALK = {
    .name = "walk", .run = run_walk, .returns = RETURNS_TWO_INTS, .scratch = "5*n",
    .doc = "walk(start, middle, target, back_side, order, n, n_order, total, min_length, chain_id, members, offsets)\n"
           "    -> (n_chains, n_members)\n\n"
           "Section V step 4 for every start in `order`; links sorted by `sort_links`.",
    .parameters = {{"start", INPUT, "n+1", I8}, {"middle", INPUT, "n", I8}, {"target", INPUT, "total", I8},
                   {"back_side", INPUT, "total", I1}, {"order", INPUT, "n_order", I8}, {"n", SIZE},
                   {"n_order", SIZE}, {"total", SIZE}, {"min_length", INTEGER}, {"chain_id", OUTPUT, "n", I8},
                   {"members", OUTPUT, "n", I8}, {"offsets", OUTPUT, "n+1", I8}},
};

/* ---- module --------------------------------------------------------------- */

static PyObject *py_stress_sum(PyObject *module, PyObject *args) { return call(&STRESS_SUM, args); }
static PyObject *py_principal_2d(PyObject *module, PyObject *args) { return call(&PRINCIPAL_2D, args); }
static PyObject *py_exact_sum(PyObject *module, PyObject *args) { return call(&EXACT_SUM, args); }
static PyObject *py_link_mark(PyObject *module, PyObject *args) { return call(&LINK_MARK, args); }
static PyObject *py_link_fill(PyObject *module, PyObject *args) { return call(&LINK_FILL, args); }
static PyObject *py_sort_links(PyObject *module, PyObject *args) { return call(&SORT_LINKS, args); }
static PyObject *py_walk(PyObject *module, PyObject *args) { return call(&WALK, args); }

/* The module's functions: each calls its kernel, and takes its name and doc from it. */
static const struct {
    const Kernel *kernel;
    PyCFunction function;
} FUNCTIONS[] = {
    {&STRESS_SUM, py_stress_sum}, {&PRINCIPAL_2D, py_principal_2d}, {&EXACT_SUM, py_exact_sum},
    {&LINK_MARK, py_link_mark},   {&LINK_FILL, py_link_fill},       {&SORT_LINKS, py_sort_links},
    {&WALK, py_walk},
};

#define N_FUNCTIONS (sizeof FUNCTIONS / sizeof FUNCTIONS[0])

static PyMethodDef methods[N_FUNCTIONS + 1]; /* from FUNCTIONS at import; the last stays zero */

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "analysis._kernels",
    "The fast path's loops, compiled at install: a bit-identical port of analysis/_kernels_numba.py.", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void)
{
    for (size_t k = 0; k < N_FUNCTIONS; k++) {
        const Kernel *kernel = FUNCTIONS[k].kernel;
        methods[k] = (PyMethodDef){kernel->name, FUNCTIONS[k].function, METH_VARARGS, kernel->doc};
    }
    return PyModule_Create(&module);
}
