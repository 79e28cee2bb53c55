/* Novelty tables (width 1 and 2) of the width searches: the compiled twin of
 * sinergy.search.novelty.NoveltyTable, the pure-Python reference the tests compare it to (the same
 * novelty for every state, so the same states pruned, the same tables after).
 *
 * A key (any hashable: BFWS's (#g, #r)) gets, the first time it is seen, a byte per fact and,
 * while fewer than `pair_room` keys have them, a byte per ordered pair of facts (n * n bytes,
 * the smaller id first). `novelty(key, facts, added)` takes the fact ids as the reference does;
 * `state(key, state, parent)` takes a state's bytes (one per fact, non-zero when true) and finds
 * its true facts here (and, with `parent`, the facts it has that the parent lacks), where the
 * Python search spent more on listing them than on the novelty itself (rnp-8: 10,000 true facts
 * found one `bytearray.find` at a time).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    PyObject_HEAD
    Py_ssize_t n;         /* facts */
    int width;            /* 1 or 2 */
    Py_ssize_t pair_room; /* keys that get a pair table */
    PyObject *index;      /* key -> its slot (an int) */
    unsigned char **seen; /* per slot: n bytes */
    unsigned char **pairs; /* per slot: n * n bytes, or NULL (width 1 for that key) */
    Py_ssize_t n_keys, cap, n_pairs;
    Py_ssize_t *facts, *added; /* scratch: a state's true facts, and those its parent lacks */
} Table;

static void Table_dealloc(Table *self) {
    for (Py_ssize_t i = 0; i < self->n_keys; i++) {
        PyMem_Free(self->seen[i]);
        PyMem_Free(self->pairs[i]);
    }
    PyMem_Free(self->seen);
    PyMem_Free(self->pairs);
    PyMem_Free(self->facts);
    PyMem_Free(self->added);
    Py_XDECREF(self->index);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Table_init(Table *self, PyObject *args, PyObject *kwds) {
    static char *names[] = {"n_facts", "width", "pair_bytes", NULL};
    Py_ssize_t n_facts, pair_bytes = (Py_ssize_t)256 << 20;
    int width = 2;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "n|in", names, &n_facts, &width, &pair_bytes)) return -1;
    if (width != 1 && width != 2) {
        PyErr_SetString(PyExc_ValueError, "novelty width must be 1 or 2");
        return -1;
    }
    if (self->index != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "a novelty table is initialised once");
        return -1;
    }
    self->n = n_facts > 1 ? n_facts : 1;
    self->width = width;
    self->pair_room = 0; /* the reference's pair_bytes // (n * n) keys get pairs */
    if (width == 2 && pair_bytes > 0 && (double)self->n * (double)self->n <= (double)PY_SSIZE_T_MAX)
        self->pair_room = pair_bytes / (self->n * self->n);
    self->index = PyDict_New();
    self->facts = PyMem_Malloc((size_t)self->n * sizeof(Py_ssize_t));
    self->added = PyMem_Malloc((size_t)self->n * sizeof(Py_ssize_t));
    if (self->index == NULL || self->facts == NULL || self->added == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

/* The slot of `key`, made (with its tables) when new; -1 on error. */
static Py_ssize_t slot_of(Table *self, PyObject *key) {
    PyObject *found = PyDict_GetItemWithError(self->index, key);
    if (found != NULL) return PyLong_AsSsize_t(found);
    if (PyErr_Occurred()) return -1;
    if (self->n_keys == self->cap) {
        Py_ssize_t cap = self->cap ? self->cap * 2 : 16;
        unsigned char **seen = PyMem_Realloc(self->seen, (size_t)cap * sizeof(*seen));
        if (seen == NULL) goto nomem;
        self->seen = seen;
        unsigned char **pairs = PyMem_Realloc(self->pairs, (size_t)cap * sizeof(*pairs));
        if (pairs == NULL) goto nomem;
        self->pairs = pairs;
        self->cap = cap;
    }
    unsigned char *seen = PyMem_Calloc((size_t)self->n, 1);
    if (seen == NULL) goto nomem;
    unsigned char *pairs = NULL;
    if (self->n_pairs < self->pair_room) { /* the reference: room while fewer keys have pairs */
        pairs = PyMem_Calloc((size_t)self->n * (size_t)self->n, 1);
        if (pairs == NULL) {
            PyMem_Free(seen);
            goto nomem;
        }
        self->n_pairs++;
    }
    PyObject *value = PyLong_FromSsize_t(self->n_keys);
    if (value == NULL || PyDict_SetItem(self->index, key, value) < 0) {
        Py_XDECREF(value);
        PyMem_Free(seen);
        PyMem_Free(pairs);
        if (pairs != NULL) self->n_pairs--;
        return -1;
    }
    Py_DECREF(value);
    self->seen[self->n_keys] = seen;
    self->pairs[self->n_keys] = pairs;
    return self->n_keys++;
nomem:
    PyErr_NoMemory();
    return -1;
}

/* The novelty of the state of true `facts` (n_facts of them), checking `new` (its facts the
 * parent lacked, or all of them), recorded under slot `k`: the reference's loops. */
static long novelty_of(Table *self, Py_ssize_t k, const Py_ssize_t *facts, Py_ssize_t n_facts,
                       const Py_ssize_t *new, Py_ssize_t n_new) {
    unsigned char *seen = self->seen[k], *pairs = self->pairs[k];
    Py_ssize_t n = self->n;
    long found = pairs != NULL ? self->width + 1 : 2;
    for (Py_ssize_t i = 0; i < n_new; i++)
        if (!seen[new[i]]) {
            seen[new[i]] = 1;
            found = 1;
        }
    if (pairs == NULL) return found;
    for (Py_ssize_t i = 0; i < n_new; i++) {
        Py_ssize_t f = new[i];
        for (Py_ssize_t j = 0; j < n_facts; j++) {
            Py_ssize_t g = facts[j];
            if (f == g) continue;
            Py_ssize_t at = f < g ? f * n + g : g * n + f;
            if (!pairs[at]) {
                pairs[at] = 1;
                if (found > 2) found = 2;
            }
        }
    }
    return found;
}

/* Fact ids from a sequence of ints, in a new array (*out, PyMem_Free it); the count, or -1 on error. */
static Py_ssize_t ids_of(Table *self, PyObject *seq_obj, Py_ssize_t **out, const char *what) {
    PyObject *seq = PySequence_Fast(seq_obj, what);
    if (seq == NULL) return -1;
    Py_ssize_t len = PySequence_Fast_GET_SIZE(seq);
    Py_ssize_t *ids = PyMem_Malloc((size_t)(len ? len : 1) * sizeof(Py_ssize_t));
    if (ids == NULL) {
        Py_DECREF(seq);
        PyErr_NoMemory();
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t i = 0; i < len; i++) {
        Py_ssize_t f = PyLong_AsSsize_t(items[i]);
        if (f == -1 && PyErr_Occurred()) goto fail;
        if (f < 0 || f >= self->n) {
            PyErr_Format(PyExc_IndexError, "fact %zd out of range", f);
            goto fail;
        }
        ids[i] = f;
    }
    Py_DECREF(seq);
    *out = ids;
    return len;
fail:
    Py_DECREF(seq);
    PyMem_Free(ids);
    return -1;
}

static PyObject *Table_novelty(Table *self, PyObject *args) {
    PyObject *key, *facts_obj, *added_obj = Py_None, *out = NULL;
    if (!PyArg_ParseTuple(args, "OO|O", &key, &facts_obj, &added_obj)) return NULL;
    Py_ssize_t *facts = NULL, *added = NULL;
    Py_ssize_t n_facts = ids_of(self, facts_obj, &facts, "facts must be a sequence of fact ids"), n_added = 0;
    if (n_facts < 0) return NULL;
    if (added_obj != Py_None && (n_added = ids_of(self, added_obj, &added, "added must be a sequence of fact ids")) < 0)
        goto done;
    Py_ssize_t k = slot_of(self, key);
    if (k < 0) goto done;
    out = PyLong_FromLong(added != NULL ? novelty_of(self, k, facts, n_facts, added, n_added)
                                        : novelty_of(self, k, facts, n_facts, facts, n_facts));
done:
    PyMem_Free(facts);
    PyMem_Free(added);
    return out;
}

static PyObject *Table_state(Table *self, PyObject *args) {
    PyObject *key, *state_obj, *parent_obj = Py_None;
    if (!PyArg_ParseTuple(args, "OO|O", &key, &state_obj, &parent_obj)) return NULL;
    Py_buffer state, parent;
    if (PyObject_GetBuffer(state_obj, &state, PyBUF_SIMPLE) < 0) return NULL;
    int has_parent = parent_obj != Py_None;
    if (has_parent && PyObject_GetBuffer(parent_obj, &parent, PyBUF_SIMPLE) < 0) {
        PyBuffer_Release(&state);
        return NULL;
    }
    PyObject *out = NULL;
    if (state.len != self->n || (has_parent && parent.len != self->n)) {
        PyErr_Format(PyExc_ValueError, "a state of %zd facts is needed", self->n);
        goto done;
    }
    const unsigned char *s = state.buf, *p = has_parent ? parent.buf : NULL;
    Py_ssize_t n = self->n, n_facts = 0, n_added = 0, i = 0;
    while (i < n) {
        /* skip eight false facts at a time (most facts of a large task are false) */
        if (i + 8 <= n) {
            uint64_t word;
            memcpy(&word, s + i, 8);
            if (word == 0) {
                i += 8;
                continue;
            }
        }
        if (s[i]) {
            self->facts[n_facts++] = i;
            if (p != NULL && !p[i]) self->added[n_added++] = i;
        }
        i++;
    }
    Py_ssize_t k = slot_of(self, key);
    if (k < 0) goto done;
    out = PyLong_FromLong(p != NULL ? novelty_of(self, k, self->facts, n_facts, self->added, n_added)
                                    : novelty_of(self, k, self->facts, n_facts, self->facts, n_facts));
done:
    PyBuffer_Release(&state);
    if (has_parent) PyBuffer_Release(&parent);
    return out;
}

static PyObject *Table_nbytes(Table *self, PyObject *Py_UNUSED(ignored)) {
    return PyLong_FromSsize_t(self->n_keys * self->n + self->n_pairs * self->n * self->n);
}

static PyObject *Table_get_keys(Table *self, void *Py_UNUSED(closure)) { return PyLong_FromSsize_t(self->n_keys); }
static PyObject *Table_get_n(Table *self, void *Py_UNUSED(closure)) { return PyLong_FromSsize_t(self->n); }
static PyObject *Table_get_width(Table *self, void *Py_UNUSED(closure)) { return PyLong_FromLong(self->width); }

static PyGetSetDef Table_getset[] = {
    {"keys", (getter)Table_get_keys, NULL, "the keys seen", NULL},
    {"n", (getter)Table_get_n, NULL, "the facts", NULL},
    {"width", (getter)Table_get_width, NULL, "the width (1 or 2)", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyMethodDef Table_methods[] = {
    {"novelty", (PyCFunction)Table_novelty, METH_VARARGS,
     "novelty(key, facts, added=None) -> int: the novelty of the state of true facts under key, recorded"},
    {"state", (PyCFunction)Table_state, METH_VARARGS,
     "state(key, state, parent=None) -> int: novelty() of a state's bytes (parent: its parent's, recorded under the "
     "same key)"},
    {"nbytes", (PyCFunction)Table_nbytes, METH_NOARGS, "nbytes() -> int: the bytes its tables take"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject TableType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sinergy.search._novelty.Table",
    .tp_basicsize = sizeof(Table),
    .tp_dealloc = (destructor)Table_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Facts and pairs of facts seen, per key: sinergy.search.novelty.NoveltyTable in C.",
    .tp_methods = Table_methods,
    .tp_getset = Table_getset,
    .tp_init = (initproc)Table_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_novelty", "The width searches' novelty tables in C.", -1, NULL, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__novelty(void) {
    if (PyType_Ready(&TableType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&TableType);
    if (PyModule_AddObject(m, "Table", (PyObject *)&TableType) < 0) {
        Py_DECREF(&TableType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
