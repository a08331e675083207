/* The compiled module of tools/chroot/abi3_probe.py's cp312-abi3 wheels: built once with
 * Py_LIMITED_API = 3.12 (only the stable ABI of CPython 3.12, so the one binary loads in every
 * CPython 3.12 and newer), shipped as `<package>/_native.abi3.so`.
 *
 * `_native.limited_api()` returns the Py_LIMITED_API value it was built with (0x030c0000) and
 * `_native.add(a, b)` returns a + b for two ints: a call through the stable ABI that the probe
 * checks against Python's own sum. */
#define Py_LIMITED_API 0x030c0000
#include <Python.h>

static PyObject* limited_api(PyObject* self, PyObject* args) {
  (void)self;
  (void)args;
  return PyLong_FromLong(Py_LIMITED_API);
}

static PyObject* add(PyObject* self, PyObject* args) {
  (void)self;
  long a = 0, b = 0;
  if (!PyArg_ParseTuple(args, "ll", &a, &b)) return NULL;
  return PyLong_FromLong(a + b);
}

static PyMethodDef methods[] = {
    {"limited_api", limited_api, METH_NOARGS, "The Py_LIMITED_API value of the build."},
    {"add", add, METH_VARARGS, "a + b for two ints."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_native", NULL, 0, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__native(void) { return PyModuleDef_Init(&module); }
