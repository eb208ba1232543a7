/* Calls from Python: every kernel's arguments read and checked by its table, its loop run
 * without the GIL, its buffers released (see _kernels.h).
 */

#include "_kernels.h"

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
PyObject *forcechains_kernels_call(const Kernel *kernel, PyObject *args)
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
