/* sinergy.gp._programs: random GP programs grown in C, draw for draw as
 * sinergy.gp.programs.random_program_reference grows them with a random.Random.
 *
 * The generator's state comes in as random.Random.getstate()'s middle item (624 words and an
 * index) and goes back out the same way: the draws are Python's own MT19937 (the algorithm of
 * CPython's Modules/_randommodule.c, genrand_uint32), and a draw below n is randrange(n)'s
 * rejection loop over getrandbits(n.bit_length()), which for k <= 32 bits is one word shifted
 * right by 32 - k. The tree is grown depth first with an explicit stack, as the Python version
 * in programs.py does; the tests compare the programs and the states left to the reference.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>

#define MT_N 624
#define MT_M 397

typedef struct {
    uint32_t mt[MT_N];
    int index;
} MT;

static uint32_t genrand(MT *s) {
    static const uint32_t mag01[2] = {0x0U, 0x9908b0dfU};
    uint32_t y;
    uint32_t *mt = s->mt;
    if (s->index >= MT_N) {
        int kk;
        for (kk = 0; kk < MT_N - MT_M; kk++) {
            y = (mt[kk] & 0x80000000U) | (mt[kk + 1] & 0x7fffffffU);
            mt[kk] = mt[kk + MT_M] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        for (; kk < MT_N - 1; kk++) {
            y = (mt[kk] & 0x80000000U) | (mt[kk + 1] & 0x7fffffffU);
            mt[kk] = mt[kk + (MT_M - MT_N)] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        y = (mt[MT_N - 1] & 0x80000000U) | (mt[0] & 0x7fffffffU);
        mt[MT_N - 1] = mt[MT_M - 1] ^ (y >> 1) ^ mag01[y & 0x1U];
        s->index = 0;
    }
    y = mt[s->index++];
    y ^= (y >> 11);
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= (y >> 18);
    return y;
}

static int bit_length(long long n) {
    int k = 0;
    while (n > 0) {
        k++;
        n >>= 1;
    }
    return k;
}

/* randrange(n), n >= 1 and below 2**32: getrandbits(k) is one word >> (32 - k) */
static inline long long below(MT *s, long long n, int k) {
    long long r = (long long)(genrand(s) >> (32 - k));
    while (r >= n)
        r = (long long)(genrand(s) >> (32 - k));
    return r;
}

static int read_state(PyObject *state, MT *s) {
    if (!PyTuple_Check(state) || PyTuple_GET_SIZE(state) != MT_N + 1) {
        PyErr_SetString(PyExc_ValueError, "state: a tuple of 625 ints (random.Random.getstate()[1])");
        return -1;
    }
    for (Py_ssize_t i = 0; i < MT_N; i++) {
        unsigned long w = PyLong_AsUnsignedLong(PyTuple_GET_ITEM(state, i));
        if (w == (unsigned long)-1 && PyErr_Occurred())
            return -1;
        s->mt[i] = (uint32_t)w;
    }
    long index = PyLong_AsLong(PyTuple_GET_ITEM(state, MT_N));
    if (index == -1 && PyErr_Occurred())
        return -1;
    if (index < 0 || index > MT_N) {
        PyErr_SetString(PyExc_ValueError, "state: index out of range");
        return -1;
    }
    s->index = (int)index;
    return 0;
}

static PyObject *write_state(const MT *s) {
    PyObject *out = PyTuple_New(MT_N + 1);
    if (out == NULL)
        return NULL;
    for (Py_ssize_t i = 0; i < MT_N; i++) {
        PyObject *w = PyLong_FromUnsignedLong(s->mt[i]);
        if (w == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(out, i, w);
    }
    PyObject *index = PyLong_FromLong(s->index);
    if (index == NULL) {
        Py_DECREF(out);
        return NULL;
    }
    PyTuple_SET_ITEM(out, MT_N, index);
    return out;
}

/* a list of ints as a malloc'd array (*n items); NULL with an exception set on failure */
static long long *read_ints(PyObject *list, Py_ssize_t *n, const char *what) {
    if (!PyList_Check(list)) {
        PyErr_Format(PyExc_TypeError, "%s: a list of ints", what);
        return NULL;
    }
    *n = PyList_GET_SIZE(list);
    long long *out = malloc(sizeof(long long) * (size_t)(*n > 0 ? *n : 1));
    if (out == NULL) {
        PyErr_NoMemory();
        return NULL;
    }
    for (Py_ssize_t i = 0; i < *n; i++) {
        out[i] = PyLong_AsLongLong(PyList_GET_ITEM(list, i));
        if (out[i] == -1 && PyErr_Occurred()) {
            free(out);
            return NULL;
        }
    }
    return out;
}

typedef struct {
    long long *items;
    Py_ssize_t n, cap;
} Buffer;

static int append(Buffer *b, long long v) {
    if (b->n == b->cap) {
        Py_ssize_t cap = b->cap ? 2 * b->cap : 64;
        long long *items = realloc(b->items, sizeof(long long) * (size_t)cap);
        if (items == NULL)
            return -1;
        b->items = items;
        b->cap = cap;
    }
    b->items[b->n++] = v;
    return 0;
}

typedef struct {
    const long long *functions, *op_terminals, *arity;
    Py_ssize_t nf, n_opt, n_arity;
    long long n_terms, n_ops, max_depth, give_up;
    int full;
} Spec;

/* 0: grown into out; 1: passed give_up; -1: out of memory, or an arity out of range */
static int grow(MT *s, const Spec *p, Buffer *out) {
    long long leaves = p->n_opt + (p->n_terms ? 1 : 0);
    long long nfl = p->nf + leaves;
    int kf = bit_length(p->nf), kfl = bit_length(nfl), kl = bit_length(leaves), kt = bit_length(p->n_terms);
    Buffer codes = {NULL, 0, 0}, left = {NULL, 0, 0};
    int status = 0;
    for (;;) {
        if (p->max_depth - codes.n > 1 && p->nf) {
            int inner = p->full || below(s, nfl, kfl) < p->nf;
            if (inner) {
                long long code = p->functions[below(s, p->nf, kf)];
                if (code < 0 || code >= p->n_arity || append(&codes, code) || append(&left, p->arity[code])) {
                    status = -1;
                    break;
                }
                continue;
            }
        }
        long long r = below(s, leaves, kl);
        long long leaf = r < p->n_opt ? p->op_terminals[r] : p->n_ops + below(s, p->n_terms, kt);
        if (append(out, leaf)) {
            status = -1;
            break;
        }
        int done = 1;
        while (codes.n) { /* the nodes this leaf completes, innermost first */
            if (--left.items[left.n - 1]) {
                done = 0;
                break;
            }
            left.n--;
            if (append(out, codes.items[--codes.n])) {
                status = -1;
                break;
            }
            if (p->give_up >= 0 && out->n > p->give_up) {
                status = 1;
                break;
            }
        }
        if (status || done)
            break;
    }
    free(codes.items);
    free(left.items);
    return status;
}

static PyObject *programs_grow(PyObject *self, PyObject *args) {
    PyObject *state, *functions, *op_terminals, *arity;
    long long n_terms, n_ops, max_depth, give_up;
    int full;
    if (!PyArg_ParseTuple(args, "OO!O!O!LLLpL", &state, &PyList_Type, &functions, &PyList_Type, &op_terminals,
                          &PyList_Type, &arity, &n_terms, &n_ops, &max_depth, &full, &give_up))
        return NULL;
    MT s;
    if (read_state(state, &s))
        return NULL;
    Spec p = {NULL, NULL, NULL, 0, 0, 0, n_terms, n_ops, max_depth, give_up, full};
    long long *f = read_ints(functions, &p.nf, "functions");
    long long *o = f ? read_ints(op_terminals, &p.n_opt, "op_terminals") : NULL;
    long long *a = o ? read_ints(arity, &p.n_arity, "arity") : NULL;
    PyObject *result = NULL;
    if (a != NULL) {
        p.functions = f;
        p.op_terminals = o;
        p.arity = a;
        long long leaves = p.n_opt + (n_terms ? 1 : 0);
        if (leaves < 1 || p.nf + leaves >= ((long long)1 << 32) || n_terms >= ((long long)1 << 32) || n_terms < 0) {
            PyErr_SetString(PyExc_ValueError, "grow: no leaf to draw, or more than 2**32 choices");
        } else {
            Buffer out = {NULL, 0, 0};
            int status = grow(&s, &p, &out);
            if (status < 0) {
                PyErr_NoMemory();
            } else {
                PyObject *program = Py_None;
                Py_INCREF(program);
                if (status == 0) {
                    Py_DECREF(program);
                    program = PyList_New(out.n);
                    for (Py_ssize_t i = 0; program != NULL && i < out.n; i++) {
                        PyObject *c = PyLong_FromLongLong(out.items[i]);
                        if (c == NULL) {
                            Py_CLEAR(program);
                            break;
                        }
                        PyList_SET_ITEM(program, i, c);
                    }
                }
                PyObject *after = program ? write_state(&s) : NULL;
                if (after != NULL)
                    result = Py_BuildValue("(NN)", program, after);
                else
                    Py_XDECREF(program);
            }
            free(out.items);
        }
    }
    free(f);
    free(o);
    free(a);
    return result;
}

static PyMethodDef methods[] = {
    {"grow", programs_grow, METH_VARARGS,
     "grow(state, functions, op_terminals, arity, n_terminals, n_ops, max_depth, full, give_up)"
     " -> (program or None past give_up (-1: no cap), the generator's state after)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_programs", NULL, -1, methods};

PyMODINIT_FUNC PyInit__programs(void) { return PyModule_Create(&module); }
