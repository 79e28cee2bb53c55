/* The lifted successor generator's join loop in C: the compiled core of
 * sinergy.compile.successors (whose SuccessorGenerator.reference is the pure-Python
 * implementation this one is tested against: the same instantiations, in the same order).
 *
 * The plan comes once, at construction, from SuccessorGenerator: per step of the binding order,
 * the parameter it binds, where its values come from (every object of its type; a static atom's
 * index table, a dict keyed by the other arguments; or a row or column of the state's bytes),
 * the id filter the produced values pass (an interval, or a mask over object ids) and the atoms
 * to test once it is bound. Per call: the depth-first join, each step's values rotated to start
 * at the first one >= start[parameter], and one tuple per instantiation in a list (at most `limit`:
 * the caller goes on from there in Python, where a call could ask for millions).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int is_var;  /* 1: env[v]; 0: the constant v */
    long v;
    long lo, n;  /* the predicate's parameter type at this argument: ids [lo, lo + n) */
    long stride;
} Arg;

typedef struct {
    int is_static;
    long base;
    int nargs;
    Arg *args;
} Check;

typedef struct {
    int param;
    int kind;  /* 0: every object (values); 1: a static index table; 2: a row of the state */
    long *values;
    Py_ssize_t nvalues;
    PyObject *table;  /* kind 1 */
    long fid0, lo, count, stride;  /* kind 2: fid of value lo with the others' parts left out */
    int nbound;
    Arg *bound;  /* the arguments other than the produced one */
    long span_lo, span_hi;  /* the filter: an interval, or (mask != NULL) a mask of object ids */
    unsigned char *mask;
    long mask_len;
    int nchecks;
    Check *checks;
} Step;

typedef struct {
    PyObject_HEAD
    int nsteps;
    Step *steps;
    int nground;
    Check *ground;
    PyObject *static_facts;
} Generator;

static long arg_value(const Arg *a, const long *env) { return a->is_var ? env[a->v] : a->v; }

static int in_range(const Arg *a, long x) { return a->lo <= x && x < a->lo + a->n; }

/* 1 when the atom holds, 0 when not, -1 on a Python error. */
static int holds(const Generator *g, const Check *c, const unsigned char *facts, Py_ssize_t nfacts, const long *env) {
    long fid = c->base;
    for (int i = 0; i < c->nargs; i++) {
        long x = arg_value(&c->args[i], env);
        if (!in_range(&c->args[i], x)) return 0;
        fid += x * c->args[i].stride;
    }
    if (c->is_static) {
        PyObject *key = PyLong_FromLong(fid);
        if (key == NULL) return -1;
        int found = PySet_Contains(g->static_facts, key);
        Py_DECREF(key);
        return found;
    }
    return fid >= 0 && fid < nfacts && facts[fid];
}

static int passes(const Step *s, long x) {
    if (s->mask != NULL) return x >= 0 && x < s->mask_len && s->mask[x];
    return s->span_lo <= x && x < s->span_hi;
}

/* The step's values (ascending) into *out (malloc'd unless it is s->values): their number, or -1. */
static Py_ssize_t produce(const Step *s, const unsigned char *facts, Py_ssize_t nfacts, const long *env, long **out) {
    if (s->kind == 0) {
        *out = s->values;
        return s->nvalues;
    }
    *out = NULL;
    if (s->kind == 1) {
        PyObject *key = PyTuple_New(s->nbound);
        if (key == NULL) return -1;
        for (int i = 0; i < s->nbound; i++) {
            long x = arg_value(&s->bound[i], env);
            if (!in_range(&s->bound[i], x)) {
                Py_DECREF(key);
                return 0;
            }
            PyObject *v = PyLong_FromLong(x);
            if (v == NULL) {
                Py_DECREF(key);
                return -1;
            }
            PyTuple_SET_ITEM(key, i, v);
        }
        PyObject *found = PyDict_GetItemWithError(s->table, key);
        Py_DECREF(key);
        if (found == NULL) return PyErr_Occurred() ? -1 : 0;
        if (!PyList_Check(found)) {
            PyErr_SetString(PyExc_TypeError, "a static index table's values must be lists");
            return -1;
        }
        Py_ssize_t n = PyList_GET_SIZE(found);
        long *buf = malloc(sizeof(long) * (n ? n : 1));
        if (buf == NULL) {
            PyErr_NoMemory();
            return -1;
        }
        Py_ssize_t k = 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            long x = PyLong_AsLong(PyList_GET_ITEM(found, i));
            if (x == -1 && PyErr_Occurred()) {
                free(buf);
                return -1;
            }
            if (passes(s, x)) buf[k++] = x;
        }
        *out = buf;
        return k;
    }
    long fid = s->fid0;
    for (int i = 0; i < s->nbound; i++) {
        long x = arg_value(&s->bound[i], env);
        if (!in_range(&s->bound[i], x)) return 0;
        fid += x * s->bound[i].stride;
    }
    long *buf = malloc(sizeof(long) * (s->count ? s->count : 1));
    if (buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    Py_ssize_t k = 0;
    for (long j = 0; j < s->count; j++) {
        long f = fid + j * s->stride;
        if (f >= 0 && f < nfacts && facts[f] && passes(s, s->lo + j)) buf[k++] = s->lo + j;
    }
    *out = buf;
    return k;
}

static int emit(const Generator *g, const long *env, PyObject *out) {
    PyObject *t = PyTuple_New(g->nsteps);
    if (t == NULL) return -1;
    for (int i = 0; i < g->nsteps; i++) {
        PyObject *v = PyLong_FromLong(env[i]);
        if (v == NULL) {
            Py_DECREF(t);
            return -1;
        }
        PyTuple_SET_ITEM(t, i, v);
    }
    int r = PyList_Append(out, t);
    Py_DECREF(t);
    return r;
}

/* 0: go on; 1: the list holds `limit` instantiations (stop); -1: a Python error. */
static int extend(const Generator *g, int step, const unsigned char *facts, Py_ssize_t nfacts, long *env,
                  const long *start, Py_ssize_t limit, PyObject *out) {
    const Step *s = &g->steps[step];
    long *values;
    Py_ssize_t n = produce(s, facts, nfacts, env, &values);
    if (n < 0) return -1;
    int status = 0;
    /* rotated: from the first value >= start on, then the ones before it */
    Py_ssize_t lo = 0, hi = n;
    long first = start[s->param];
    while (lo < hi) {
        Py_ssize_t mid = (lo + hi) / 2;
        if (values[mid] < first) lo = mid + 1; else hi = mid;
    }
    for (Py_ssize_t k = 0; k < n && status == 0; k++) {
        Py_ssize_t i = lo + k;
        if (i >= n) i -= n;
        env[s->param] = values[i];
        int ok = 1;
        for (int c = 0; c < s->nchecks && ok; c++) {
            ok = holds(g, &s->checks[c], facts, nfacts, env);
            if (ok < 0) status = -1;
        }
        if (ok <= 0) continue;
        if (step < g->nsteps - 1) {
            status = extend(g, step + 1, facts, nfacts, env, start, limit, out);
        } else {
            status = emit(g, env, out);
            if (status == 0 && PyList_GET_SIZE(out) >= limit) status = 1;
        }
    }
    if (values != s->values) free(values);
    return status;
}

static PyObject *Generator_candidates(Generator *self, PyObject *args) {
    Py_buffer facts;
    PyObject *start_obj;
    Py_ssize_t limit = PY_SSIZE_T_MAX;
    if (!PyArg_ParseTuple(args, "y*O|n", &facts, &start_obj, &limit)) return NULL;
    if (limit < 1) limit = 1;
    PyObject *out = NULL;
    long *env = calloc(self->nsteps + 1, sizeof(long));
    long *start = calloc(self->nsteps + 1, sizeof(long));
    PyObject *seq = PySequence_Fast(start_obj, "start must be a sequence");
    if (env == NULL || start == NULL || seq == NULL) {
        if (seq != NULL) PyErr_NoMemory();
        goto done;
    }
    if (PySequence_Fast_GET_SIZE(seq) < self->nsteps) {
        PyErr_SetString(PyExc_ValueError, "start has fewer values than the schema has parameters");
        goto done;
    }
    for (int i = 0; i < self->nsteps; i++) {
        start[i] = PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, i));
        if (start[i] == -1 && PyErr_Occurred()) goto done;
    }
    out = PyList_New(0);
    if (out == NULL) goto done;
    const unsigned char *bytes = facts.buf;
    for (int c = 0; c < self->nground; c++) {
        int ok = holds(self, &self->ground[c], bytes, facts.len, env);
        if (ok < 0) goto fail;
        if (!ok) goto done;
    }
    if (self->nsteps == 0) {
        PyObject *empty = PyTuple_New(0);
        if (empty == NULL || PyList_Append(out, empty) < 0) {
            Py_XDECREF(empty);
            goto fail;
        }
        Py_DECREF(empty);
    } else if (extend(self, 0, bytes, facts.len, env, start, limit, out) < 0) {
        goto fail;
    }
    goto done;
fail:
    Py_CLEAR(out);
done:
    Py_XDECREF(seq);
    free(env);
    free(start);
    PyBuffer_Release(&facts);
    return out;
}

/* -- construction from the plan's Python tuples -------------------------------------------- */

static int long_at(PyObject *t, Py_ssize_t i, long *out) {
    PyObject *item = PySequence_GetItem(t, i);
    if (item == NULL) return -1;
    *out = PyLong_AsLong(item);
    Py_DECREF(item);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

/* a zeroed array of one item of `size` bytes per element of seq (at least one item), the count
   in *n; NULL with the error set on failure */
static void *items_for(PyObject *seq, int *n, size_t size) {
    Py_ssize_t k = PySequence_Size(seq);
    if (k < 0) return NULL;
    *n = (int)k;
    void *out = calloc(k ? k : 1, size);
    if (out == NULL) PyErr_NoMemory();
    return out;
}

/* args: a sequence of (is_var, v, lo, n, stride) */
static int read_args(PyObject *seq, int *n, Arg **out) {
    *out = items_for(seq, n, sizeof(Arg));
    if (*out == NULL) return -1;
    for (Py_ssize_t i = 0; i < *n; i++) {
        PyObject *a = PySequence_GetItem(seq, i);
        if (a == NULL) return -1;
        long v[5];
        for (int j = 0; j < 5; j++) {
            if (long_at(a, j, &v[j]) < 0) {
                Py_DECREF(a);
                return -1;
            }
        }
        Py_DECREF(a);
        (*out)[i] = (Arg){(int)v[0], v[1], v[2], v[3], v[4]};
    }
    return 0;
}

/* checks: a sequence of (is_static, base, args) */
static int read_checks(PyObject *seq, int *n, Check **out) {
    *out = items_for(seq, n, sizeof(Check));
    if (*out == NULL) return -1;
    for (Py_ssize_t i = 0; i < *n; i++) {
        PyObject *c = PySequence_GetItem(seq, i);
        if (c == NULL) return -1;
        long is_static, base;
        PyObject *args = NULL;
        int r = long_at(c, 0, &is_static) < 0 || long_at(c, 1, &base) < 0 || (args = PySequence_GetItem(c, 2)) == NULL;
        if (!r) r = read_args(args, &(*out)[i].nargs, &(*out)[i].args) < 0;
        Py_XDECREF(args);
        Py_DECREF(c);
        if (r) return -1;
        (*out)[i].is_static = (int)is_static;
        (*out)[i].base = base;
    }
    return 0;
}

static int read_longs(PyObject *seq, Py_ssize_t *n, long **out) {
    PyObject *fast = PySequence_Fast(seq, "a sequence of ints is needed");
    if (fast == NULL) return -1;
    *n = PySequence_Fast_GET_SIZE(fast);
    *out = malloc(sizeof(long) * (*n ? *n : 1));
    if (*out == NULL) {
        Py_DECREF(fast);
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < *n; i++) {
        (*out)[i] = PyLong_AsLong(PySequence_Fast_GET_ITEM(fast, i));
        if ((*out)[i] == -1 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* a step: (param, kind, values, table, fid0, lo, count, stride, bound, span_lo, span_hi, mask, checks) */
static int read_step(PyObject *t, Step *s) {
    long param, kind;
    if (long_at(t, 0, &param) < 0 || long_at(t, 1, &kind) < 0) return -1;
    s->param = (int)param;
    s->kind = (int)kind;
    PyObject *values = PySequence_GetItem(t, 2);
    if (values == NULL) return -1;
    int r = read_longs(values, &s->nvalues, &s->values);
    Py_DECREF(values);
    if (r < 0) return -1;
    s->table = PySequence_GetItem(t, 3);
    if (s->table == NULL) return -1;
    if (s->kind == 1 && !PyDict_Check(s->table)) {
        PyErr_SetString(PyExc_TypeError, "a static producer's table must be a dict");
        return -1;
    }
    if (long_at(t, 4, &s->fid0) < 0 || long_at(t, 5, &s->lo) < 0 || long_at(t, 6, &s->count) < 0 ||
        long_at(t, 7, &s->stride) < 0)
        return -1;
    PyObject *bound = PySequence_GetItem(t, 8);
    if (bound == NULL) return -1;
    r = read_args(bound, &s->nbound, &s->bound);
    Py_DECREF(bound);
    if (r < 0 || long_at(t, 9, &s->span_lo) < 0 || long_at(t, 10, &s->span_hi) < 0) return -1;
    PyObject *mask = PySequence_GetItem(t, 11);
    if (mask == NULL) return -1;
    if (mask != Py_None) {
        if (!PyBytes_Check(mask)) {
            Py_DECREF(mask);
            PyErr_SetString(PyExc_TypeError, "a step's mask must be bytes or None");
            return -1;
        }
        s->mask_len = (long)PyBytes_GET_SIZE(mask);
        s->mask = malloc(s->mask_len ? s->mask_len : 1);
        if (s->mask == NULL) {
            Py_DECREF(mask);
            PyErr_NoMemory();
            return -1;
        }
        memcpy(s->mask, PyBytes_AS_STRING(mask), s->mask_len);
    }
    Py_DECREF(mask);
    PyObject *checks = PySequence_GetItem(t, 12);
    if (checks == NULL) return -1;
    r = read_checks(checks, &s->nchecks, &s->checks);
    Py_DECREF(checks);
    return r;
}

static void free_checks(Check *c, int n) {
    if (c == NULL) return;
    for (int i = 0; i < n; i++) free(c[i].args);
    free(c);
}

static void Generator_dealloc(Generator *self) {
    if (self->steps != NULL) {
        for (int i = 0; i < self->nsteps; i++) {
            Step *s = &self->steps[i];
            free(s->values);
            Py_XDECREF(s->table);
            free(s->bound);
            free(s->mask);
            free_checks(s->checks, s->nchecks);
        }
        free(self->steps);
    }
    free_checks(self->ground, self->nground);
    Py_XDECREF(self->static_facts);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Generator_init(Generator *self, PyObject *args, PyObject *kwds) {
    PyObject *steps, *ground, *static_facts;
    static char *kwlist[] = {"steps", "ground", "static_facts", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOO", kwlist, &steps, &ground, &static_facts)) return -1;
    if (self->steps != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Generator initialised twice");
        return -1;
    }
    if (!PyAnySet_Check(static_facts)) {
        PyErr_SetString(PyExc_TypeError, "static_facts must be a set or frozenset");
        return -1;
    }
    Py_INCREF(static_facts);
    self->static_facts = static_facts;
    Py_ssize_t n = PySequence_Size(steps);
    if (n < 0) return -1;
    self->steps = calloc(n ? n : 1, sizeof(Step));
    if (self->steps == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    self->nsteps = (int)n;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *t = PySequence_GetItem(steps, i);
        if (t == NULL) return -1;
        int r = read_step(t, &self->steps[i]);
        Py_DECREF(t);
        if (r < 0) return -1;
        if (self->steps[i].param < 0 || self->steps[i].param >= n) {
            PyErr_SetString(PyExc_ValueError, "a step's parameter is out of range");
            return -1;
        }
    }
    return read_checks(ground, &self->nground, &self->ground);
}

static PyMethodDef Generator_methods[] = {
    {"candidates", (PyCFunction)Generator_candidates, METH_VARARGS,
     "candidates(facts, start, limit=no limit) -> list of tuples: the instantiations, in the binding order"
     " (the first `limit` of them)."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject GeneratorType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sinergy.compile._successors.Generator",
    .tp_basicsize = sizeof(Generator),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One schema's successor generator plan, compiled.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Generator_init,
    .tp_dealloc = (destructor)Generator_dealloc,
    .tp_methods = Generator_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_successors", "The lifted successor generator's compiled join loop.", -1, NULL,
};

PyMODINIT_FUNC PyInit__successors(void) {
    if (PyType_Ready(&GeneratorType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&GeneratorType);
    if (PyModule_AddObject(m, "Generator", (PyObject *)&GeneratorType) < 0) {
        Py_DECREF(&GeneratorType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
