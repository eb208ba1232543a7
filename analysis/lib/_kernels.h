/* Compiled loops of the fast path, built once at install (`pip install`, `make setup`).
 *
 * A line-for-line port of the numba kernels in `_kernels_numba.py`: the same
 * floating-point operations in the same order, so that the results are
 * identical bit for bit (`python -m tests.kernels_check` compares them).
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
 * (`forcechains_kernels_call`) reads them, checks every buffer, runs the loop
 * without the GIL and releases the buffers.
 *
 * One extension, `analysis.lib._kernels`, of several translation units (setup.py lists them):
 *   _kernels.h         this header: the floating-point guard, the loops' helpers, the Kernel
 *                      table and its argument kinds, and what the units export to each other
 *   _kernels_call.c    the buffers and the one table-driven wrapper, forcechains_kernels_call
 *   _kernels_stress.c  eq. (1) and eqs. (2)-(4): stress_sum, principal_2d
 *   _kernels_links.c   the correctly rounded sum of eq. (5) and eqs. (6)-(7): exact_sum, link_mark, link_fill
 *   _kernels_walks.c   Section V: sort_links, walk; the strong network's components
 *   _kernels.c         the module: its method table and PyInit__kernels
 * Every non-static name starts with forcechains_kernels_ (but PyInit__kernels); the rest is
 * static to its unit, or `static inline` here.
 */

#ifndef FORCECHAINS_KERNELS_H
#define FORCECHAINS_KERNELS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef __FAST_MATH__
#error "analysis.lib._kernels must not be compiled with -ffast-math: its results must equal the numba kernels bit for bit"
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

/* ---- the kernels' tables, as forcechains_kernels_call reads them -------- */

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

/* `kernel` called with the positional `args` of Python (_kernels_call.c). */
PyObject *forcechains_kernels_call(const Kernel *kernel, PyObject *args);

/* The kernels' tables: eq. (1) and eqs. (2)-(4) (_kernels_stress.c), */
extern const Kernel forcechains_kernels_stress_sum, forcechains_kernels_principal_2d;
/* eq. (5)'s sum and eqs. (6)-(7) (_kernels_links.c), */
extern const Kernel forcechains_kernels_exact_sum, forcechains_kernels_link_mark, forcechains_kernels_link_fill;
/* and Section V and the strong network's components (_kernels_walks.c). */
extern const Kernel forcechains_kernels_sort_links, forcechains_kernels_walk, forcechains_kernels_components;

#endif /* FORCECHAINS_KERNELS_H */
