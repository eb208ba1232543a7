/* The module analysis.lib._kernels: one Python function a kernel, named and documented by its table.
 *
 * The loops and what they share are in the other analysis/lib/_kernels* files; _kernels.h says which.
 */

#include "_kernels.h"

/* ---- module --------------------------------------------------------------- */

/* One Python function a kernel: py_NAME calls the table forcechains_kernels_NAME. */
#define FUNCTION(name)                                                      \
    static PyObject *py_##name(PyObject *module, PyObject *args)            \
    {                                                                       \
        (void)module;                                                       \
        return forcechains_kernels_call(&forcechains_kernels_##name, args); \
    }

FUNCTION(stress_sum)
FUNCTION(principal_2d)
FUNCTION(exact_sum)
FUNCTION(link_mark)
FUNCTION(link_fill)
FUNCTION(sort_links)
FUNCTION(walk)
FUNCTION(components)

/* The module's functions: each calls its kernel, and takes its name and doc from it. */
static const struct {
    const Kernel *kernel;
    PyCFunction function;
} FUNCTIONS[] = {
    {&forcechains_kernels_stress_sum, py_stress_sum}, {&forcechains_kernels_principal_2d, py_principal_2d},
    {&forcechains_kernels_exact_sum, py_exact_sum},   {&forcechains_kernels_link_mark, py_link_mark},
    {&forcechains_kernels_link_fill, py_link_fill},   {&forcechains_kernels_sort_links, py_sort_links},
    {&forcechains_kernels_walk, py_walk},             {&forcechains_kernels_components, py_components},
};

#define N_FUNCTIONS (sizeof FUNCTIONS / sizeof FUNCTIONS[0])

static PyMethodDef methods[N_FUNCTIONS + 1]; /* from FUNCTIONS at import; the last stays zero */

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "analysis.lib._kernels",
    "The fast path's loops, compiled at install: a bit-identical port of analysis/lib/_kernels_numba.py.", -1, methods,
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
