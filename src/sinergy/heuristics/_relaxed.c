/* h_add, h_max and h_FF over a ground relaxed task in flat arrays: the compiled core of
 * sinergy.heuristics.ground (whose class Reference is the pure-Python implementation this one is
 * tested against: the same values, the same supporters, helpful facts and relaxed plans).
 *
 * The task comes once, at construction, as int arrays (CSR): each unit's preconditions and
 * adds, each fact's consumer units, each unit's action, the units needing nothing, and the
 * facts some unit needs in the order first needed. Per state: Dijkstra over facts from those of
 * the state. Ties are broken exactly as the reference breaks them: facts are settled in the order
 * (cost, fact id) (a binary heap of distinct (cost, fact) keys pops them in that order, whatever
 * its layout), and a fact's supporter is the first unit reaching it at its cost, units being
 * reached in the order the reference reaches them.
 *
 * A unit's action is -1 for a derived predicate's rule: its base cost is 0 (an action's is 1), it
 * is never counted in a relaxed plan (its body is still followed) and never makes a fact helpful.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    double cost;
    int fact;
} Entry;

/* The facts reached at one integer cost (a level of the bucket queue). */
typedef struct {
    int *items;
    int len, cap;
} Bucket;

/* Costs are integers (unit costs, sums and maxima of them), so the queue is a bucket per cost,
 * each sorted by fact id when its turn comes: the same (cost, fact) order a binary heap pops in,
 * at a fraction of the cost (rnp-8: 30,000 facts). A fact settled at cost c reaches facts at
 * c + 1 or more through actions, but at c itself through a rule (cost 0): those go to `late`, a
 * heap of the current level, and the next fact settled is the smaller of the sorted bucket's next
 * and late's top, as the binary heap would pop them. Past MAX_LEVEL (an h_add of sums that
 * large) the evaluation is done again with the heap. */
#define MAX_LEVEL 65536

/* A unit's scratch while a state is evaluated, with its base cost: one cache line holds what
 * reaching it reads (its preconditions' cost so far, how many are left), not two arrays' lines. */
typedef struct {
    double cost; /* the sum (h_max: the maximum) of its preconditions' costs settled so far */
    int left;    /* its preconditions not settled yet */
    int base;    /* its own cost: 1 for an action's, 0 for a rule's (action -1) */
} UnitState;

typedef struct {
    PyObject_HEAD
    int n_facts, n_units, n_actions, n_free, n_consumed;
    double *base; /* each unit's own cost: 1 for an action's, 0 for a rule's (action -1) */
    int *action, *pre_start, *pre, *add_start, *add, *cons_start, *cons, *free_units, *consumed, *n_pre;
    int *act_start, *act_units; /* each action's units (CSR, in unit order): Core.applicable */
    /* scratch, one state at a time */
    double *cost;
    UnitState *unit;
    int *best, *stack;
    Py_ssize_t stack_cap;
    unsigned char *done, *wanted, *seen, *chosen;
    int *chosen_list;
    Entry *heap;
    Py_ssize_t heap_len, heap_cap;
    Bucket *buckets;
    int n_buckets, top_level, use_buckets, overflow;
    int level;   /* the level being settled (-1: none yet), whose late pushes go to `late` */
    int *late;   /* a binary min-heap of fact ids reached at `level` while it is settled */
    int late_len, late_cap;
} Core;

static void Core_dealloc(Core *self) {
    PyMem_Free(self->action); PyMem_Free(self->pre_start); PyMem_Free(self->pre);
    PyMem_Free(self->add_start); PyMem_Free(self->add); PyMem_Free(self->cons_start);
    PyMem_Free(self->cons); PyMem_Free(self->free_units); PyMem_Free(self->consumed);
    PyMem_Free(self->n_pre); PyMem_Free(self->act_start); PyMem_Free(self->act_units); PyMem_Free(self->base); PyMem_Free(self->late); PyMem_Free(self->cost); PyMem_Free(self->unit);
    PyMem_Free(self->best); PyMem_Free(self->stack);
    PyMem_Free(self->done); PyMem_Free(self->wanted); PyMem_Free(self->seen);
    PyMem_Free(self->chosen); PyMem_Free(self->chosen_list); PyMem_Free(self->heap);
    for (int i = 0; i < self->n_buckets; i++) PyMem_Free(self->buckets[i].items);
    PyMem_Free(self->buckets);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* A copy of an int buffer (array('i')) of `expected` items (-1: any number, stored in *n). */
static int *copy_ints(PyObject *obj, Py_ssize_t expected, int *n, const char *what) {
    Py_buffer view;
    if (PyObject_GetBuffer(obj, &view, PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (view.itemsize != sizeof(int) || (view.format && strcmp(view.format, "i") != 0)) {
        PyErr_Format(PyExc_TypeError, "%s: an array('i') is needed", what);
        PyBuffer_Release(&view);
        return NULL;
    }
    Py_ssize_t items = view.len / (Py_ssize_t)sizeof(int);
    if (expected >= 0 && items != expected) {
        PyErr_Format(PyExc_ValueError, "%s: %zd items, %zd expected", what, items, expected);
        PyBuffer_Release(&view);
        return NULL;
    }
    int *out = PyMem_Malloc((size_t)(items ? items : 1) * sizeof(int));
    if (out == NULL) {
        PyBuffer_Release(&view);
        PyErr_NoMemory();
        return NULL;
    }
    if (items) memcpy(out, view.buf, (size_t)items * sizeof(int));
    if (n) *n = (int)items;
    PyBuffer_Release(&view);
    return out;
}

static int in_range(const int *xs, int n, int hi, const char *what) {
    for (int i = 0; i < n; i++)
        if (xs[i] < 0 || xs[i] >= hi) {
            PyErr_Format(PyExc_ValueError, "%s: item %d (%d) out of range", what, i, xs[i]);
            return 0;
        }
    return 1;
}

static int starts_ok(const int *starts, int n, int total, const char *what) {
    if (starts[0] != 0 || starts[n] != total) goto bad;
    for (int i = 0; i < n; i++)
        if (starts[i] > starts[i + 1]) goto bad;
    return 1;
bad:
    PyErr_Format(PyExc_ValueError, "%s: not the offsets of %d items", what, total);
    return 0;
}

/* Each action's units (a counting sort of the units by action, rules left out). */
static int index_actions(Core *self) {
    int na = self->n_actions, nu = self->n_units;
    self->act_start = PyMem_Calloc((size_t)na + 1, sizeof(int));
    self->act_units = PyMem_Malloc((size_t)(nu ? nu : 1) * sizeof(int));
    int *next = PyMem_Malloc((size_t)(na ? na : 1) * sizeof(int));
    if (!self->act_start || !self->act_units || !next) {
        PyMem_Free(next);
        PyErr_NoMemory();
        return -1;
    }
    for (int u = 0; u < nu; u++)
        if (self->action[u] >= 0) self->act_start[self->action[u] + 1]++;
    for (int a = 0; a < na; a++) self->act_start[a + 1] += self->act_start[a];
    memcpy(next, self->act_start, (size_t)na * sizeof(int));
    for (int u = 0; u < nu; u++)
        if (self->action[u] >= 0) self->act_units[next[self->action[u]]++] = u;
    PyMem_Free(next);
    return 0;
}

static int Core_init(Core *self, PyObject *args, PyObject *kwds) {
    (void)kwds;
    int n_facts, n_actions, n_pre_items, n_add_items, n_cons_items;
    PyObject *action, *pre_start, *pre, *add_start, *add, *cons_start, *cons, *free_units, *consumed;
    if (!PyArg_ParseTuple(args, "iiOOOOOOOOO", &n_facts, &n_actions, &action, &pre_start, &pre, &add_start,
                          &add, &cons_start, &cons, &free_units, &consumed))
        return -1;
    if (self->action != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Core is initialised once");
        return -1;
    }
    if (n_facts < 0 || n_actions < 0) {
        PyErr_SetString(PyExc_ValueError, "negative sizes");
        return -1;
    }
    self->n_facts = n_facts;
    self->n_actions = n_actions;
    if (!(self->action = copy_ints(action, -1, &self->n_units, "action"))) return -1;
    int nu = self->n_units;
    if (!(self->pre_start = copy_ints(pre_start, nu + 1, NULL, "pre_start"))) return -1;
    if (!(self->pre = copy_ints(pre, -1, &n_pre_items, "pre"))) return -1;
    if (!(self->add_start = copy_ints(add_start, nu + 1, NULL, "add_start"))) return -1;
    if (!(self->add = copy_ints(add, -1, &n_add_items, "add"))) return -1;
    if (!(self->cons_start = copy_ints(cons_start, n_facts + 1, NULL, "consumer_start"))) return -1;
    if (!(self->cons = copy_ints(cons, -1, &n_cons_items, "consumer"))) return -1;
    if (!(self->free_units = copy_ints(free_units, -1, &self->n_free, "free"))) return -1;
    if (!(self->consumed = copy_ints(consumed, -1, &self->n_consumed, "consumed"))) return -1;
    for (int u = 0; u < nu; u++)
        if (self->action[u] < -1 || self->action[u] >= n_actions) {
            PyErr_Format(PyExc_ValueError, "action: item %d (%d) out of range", u, self->action[u]);
            return -1;
        }
    if (!in_range(self->pre, n_pre_items, n_facts, "pre") ||
        !in_range(self->add, n_add_items, n_facts, "add") || !in_range(self->cons, n_cons_items, nu, "consumer") ||
        !in_range(self->free_units, self->n_free, nu, "free") ||
        !in_range(self->consumed, self->n_consumed, n_facts, "consumed") ||
        !starts_ok(self->pre_start, nu, n_pre_items, "pre_start") ||
        !starts_ok(self->add_start, nu, n_add_items, "add_start") ||
        !starts_ok(self->cons_start, n_facts, n_cons_items, "consumer_start"))
        return -1;
    size_t nf = (size_t)(n_facts ? n_facts : 1), nun = (size_t)(nu ? nu : 1);
    self->n_pre = PyMem_Malloc(nun * sizeof(int));
    self->base = PyMem_Malloc(nun * sizeof(double));
    self->late_cap = 64;
    self->late = PyMem_Malloc((size_t)self->late_cap * sizeof(int));
    self->cost = PyMem_Malloc(nf * sizeof(double));
    self->unit = PyMem_Malloc(nun * sizeof(UnitState));
    self->best = PyMem_Malloc(nf * sizeof(int));
    self->done = PyMem_Malloc(nf);
    self->wanted = PyMem_Malloc(nf);
    self->seen = PyMem_Malloc(nf);
    self->chosen = PyMem_Calloc((size_t)(n_actions ? n_actions : 1), 1);
    self->chosen_list = PyMem_Malloc((size_t)(n_actions ? n_actions : 1) * sizeof(int));
    self->heap_cap = 1024;
    self->heap = PyMem_Malloc((size_t)self->heap_cap * sizeof(Entry));
    self->stack_cap = 1024;
    self->stack = PyMem_Malloc((size_t)self->stack_cap * sizeof(int));
    if (!self->n_pre || !self->base || !self->late || !self->cost || !self->unit || !self->best || !self->done ||
        !self->wanted || !self->seen || !self->chosen || !self->chosen_list || !self->heap || !self->stack) {
        PyErr_NoMemory();
        return -1;
    }
    for (int u = 0; u < nu; u++) {
        self->n_pre[u] = self->pre_start[u + 1] - self->pre_start[u];
        self->base[u] = self->action[u] < 0 ? 0.0 : 1.0;
        self->unit[u].base = self->action[u] < 0 ? 0 : 1;
    }
    return index_actions(self);
}

/* (cost, fact) ordering, lexicographic */
static inline int less(Entry a, Entry b) { return a.cost < b.cost || (a.cost == b.cost && a.fact < b.fact); }

/* `fact` into the heap of facts reached at the level being settled. */
static int push_late(Core *self, int fact) {
    if (self->late_len == self->late_cap) {
        int cap = 2 * self->late_cap;
        int *grown = PyMem_Realloc(self->late, (size_t)cap * sizeof(int));
        if (grown == NULL) return -1;
        self->late = grown;
        self->late_cap = cap;
    }
    int *h = self->late, i = self->late_len++;
    while (i > 0) {
        int parent = (i - 1) / 2;
        if (h[parent] <= fact) break;
        h[i] = h[parent];
        i = parent;
    }
    h[i] = fact;
    return 0;
}

static int pop_late(Core *self) {
    int *h = self->late, top = h[0], last = h[--self->late_len], n = self->late_len, i = 0;
    for (;;) {
        int c = 2 * i + 1;
        if (c >= n) break;
        if (c + 1 < n && h[c + 1] < h[c]) c++;
        if (h[c] >= last) break;
        h[i] = h[c];
        i = c;
    }
    if (n) h[i] = last;
    return top;
}

static int push_bucket(Core *self, double cost, int fact) {
    if (!(cost <= MAX_LEVEL) || cost != (double)(int)cost) {
        self->overflow = 1; /* the caller evaluates again with the heap */
        return 0;
    }
    int level = (int)cost;
    if (level == self->level) return push_late(self, fact); /* reached by a rule at the current cost */
    if (level >= self->n_buckets) {
        int n = self->n_buckets ? self->n_buckets : 64;
        while (n <= level) n *= 2;
        Bucket *grown = PyMem_Realloc(self->buckets, (size_t)n * sizeof(Bucket));
        if (grown == NULL) return -1;
        memset(grown + self->n_buckets, 0, (size_t)(n - self->n_buckets) * sizeof(Bucket));
        self->buckets = grown;
        self->n_buckets = n;
    }
    Bucket *b = &self->buckets[level];
    if (b->len == b->cap) {
        int cap = b->cap ? 2 * b->cap : 16;
        int *items = PyMem_Realloc(b->items, (size_t)cap * sizeof(int));
        if (items == NULL) return -1;
        b->items = items;
        b->cap = cap;
    }
    b->items[b->len++] = fact;
    if (level > self->top_level) self->top_level = level;
    return 0;
}

static int push(Core *self, double cost, int fact) {
    if (self->use_buckets) return push_bucket(self, cost, fact);
    if (self->heap_len == self->heap_cap) {
        Py_ssize_t cap = self->heap_cap * 2;
        Entry *grown = PyMem_Realloc(self->heap, (size_t)cap * sizeof(Entry));
        if (grown == NULL) return -1;
        self->heap = grown;
        self->heap_cap = cap;
    }
    Entry *h = self->heap, e = {cost, fact};
    Py_ssize_t i = self->heap_len++;
    while (i > 0) {
        Py_ssize_t parent = (i - 1) / 2;
        if (!less(e, h[parent])) break;
        h[i] = h[parent];
        i = parent;
    }
    h[i] = e;
    return 0;
}

static Entry pop(Core *self) {
    Entry *h = self->heap, top = h[0], last = h[--self->heap_len];
    Py_ssize_t n = self->heap_len, i = 0;
    for (;;) {
        Py_ssize_t c = 2 * i + 1;
        if (c >= n) break;
        if (c + 1 < n && less(h[c + 1], h[c])) c++;
        if (!less(h[c], last)) break;
        h[i] = h[c];
        i = c;
    }
    if (n) h[i] = last;
    return top;
}

/* A unit all of whose preconditions are reached: its adds get cost `cu` where that is cheaper. */
static inline int reach(Core *self, const unsigned char *facts, int u, double cu) {
    for (int k = self->add_start[u]; k < self->add_start[u + 1]; k++) {
        int g = self->add[k];
        if (!facts[g] && cu < self->cost[g]) {
            self->cost[g] = cu;
            self->best[g] = u;
            if (push(self, cu, g) < 0) return -1;
        }
    }
    return 0;
}

/* Fact f settled at cost c: its consumers get it; those it completes reach their adds. */
static inline int expand(Core *self, const unsigned char *facts, int f, double c, int maximum) {
    for (int k = self->cons_start[f]; k < self->cons_start[f + 1]; k++) {
        int u = self->cons[k];
        UnitState *st = &self->unit[u];
        if (maximum) {
            if (c > st->cost) st->cost = c;
        } else {
            st->cost += c;
        }
        if (--st->left == 0 && reach(self, facts, u, st->cost + st->base) < 0) return -1;
    }
    return 0;
}

/* Fact f popped at cost c: settled (and expanded) unless settled before or since reached cheaper. */
static inline int settle_one(Core *self, const unsigned char *facts, int f, double c, int maximum,
                             Py_ssize_t *remaining) {
    if (self->done[f] || c > self->cost[f]) return 0;
    self->done[f] = 1;
    if (self->wanted[f]) (*remaining)--;
    return expand(self, facts, f, c, maximum);
}

static int compare_ints(const void *a, const void *b) {
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* Dijkstra from `facts` until every wanted fact is settled: 1 when they all are, 0 when one is
 * unreachable, -1 on error (no memory). `maximum`: h_max's unit cost, else h_add's. */
static int settle_with(Core *self, const unsigned char *facts, const int *goals, Py_ssize_t n_goals, int maximum) {
    int nf = self->n_facts, nu = self->n_units;
    for (int level = 0; level <= self->top_level && level < self->n_buckets; level++) self->buckets[level].len = 0;
    self->top_level = 0;
    self->overflow = 0;
    self->level = -1;
    self->late_len = 0;
    for (int f = 0; f < nf; f++) {
        self->cost[f] = INFINITY;
        self->best[f] = -1;
    }
    for (int u = 0; u < nu; u++) {
        self->unit[u].cost = 0.0;
        self->unit[u].left = self->n_pre[u];
    }
    memset(self->done, 0, (size_t)nf);
    memset(self->wanted, 0, (size_t)nf);
    self->heap_len = 0;
    for (int i = 0; i < self->n_free; i++)
        if (reach(self, facts, self->free_units[i], self->base[self->free_units[i]]) < 0) return -1;
    for (int i = 0; i < self->n_consumed; i++) {
        int f = self->consumed[i];
        if (!facts[f]) continue;
        for (int k = self->cons_start[f]; k < self->cons_start[f + 1]; k++) {
            int u = self->cons[k];
            if (--self->unit[u].left == 0 && reach(self, facts, u, self->unit[u].cost + self->unit[u].base) < 0) return -1;
        }
    }
    Py_ssize_t remaining = 0;
    for (Py_ssize_t i = 0; i < n_goals; i++)
        if (!self->wanted[goals[i]]) {
            self->wanted[goals[i]] = 1;
            remaining++;
        }
    if (self->use_buckets) {
        /* a level's bucket is complete when its turn comes but for the facts rules reach at that
         * level meanwhile (into `late`); level 0 holds what rules reach from the state */
        for (int level = 0; level <= self->top_level && remaining && !self->overflow; level++) {
            int len = level < self->n_buckets ? self->buckets[level].len : 0;
            if (len) qsort(self->buckets[level].items, (size_t)len, sizeof(int), compare_ints);
            self->level = level;
            double c = (double)level;
            int i = 0;
            while (remaining && !self->overflow && (i < len || self->late_len)) {
                int f; /* the array of buckets may move, not a level's items */
                if (i < len && (!self->late_len || self->buckets[level].items[i] < self->late[0]))
                    f = self->buckets[level].items[i++];
                else
                    f = pop_late(self);
                if (settle_one(self, facts, f, c, maximum, &remaining) < 0) return -1;
            }
            self->late_len = 0;
        }
        self->level = -1;
        return remaining == 0;
    }
    while (self->heap_len && remaining) {
        Entry e = pop(self);
        if (settle_one(self, facts, e.fact, e.cost, maximum, &remaining) < 0) return -1;
    }
    return remaining == 0;
}

/* settle_with by buckets, or by the heap where a cost passes MAX_LEVEL. */
static int settle(Core *self, const unsigned char *facts, const int *goals, Py_ssize_t n_goals, int maximum) {
    self->use_buckets = 1;
    int reached = settle_with(self, facts, goals, n_goals, maximum);
    if (reached >= 0 && self->overflow) {
        self->use_buckets = 0;
        reached = settle_with(self, facts, goals, n_goals, maximum);
    }
    return reached;
}

static int stack_push(Core *self, Py_ssize_t *n, int f) {
    if (*n == self->stack_cap) {
        Py_ssize_t cap = self->stack_cap * 2;
        int *grown = PyMem_Realloc(self->stack, (size_t)cap * sizeof(int));
        if (grown == NULL) return -1;
        self->stack = grown;
        self->stack_cap = cap;
    }
    self->stack[(*n)++] = f;
    return 0;
}

static int add_int(PyObject *set, int x) {
    PyObject *v = PyLong_FromLong(x);
    if (v == NULL) return -1;
    int r = PySet_Add(set, v);
    Py_DECREF(v);
    return r;
}

/* The relaxed plan from the best supporters, back from the open goals: its number of distinct
 * actions (-1 on error); `helpful` gets the facts whose supporter is applicable in `facts`,
 * `plan` the actions. */
static long relaxed_plan(Core *self, const unsigned char *facts, const int *open, Py_ssize_t n_open,
                         PyObject *helpful, PyObject *plan) {
    long count = 0, result = -1;
    Py_ssize_t n = 0;
    memset(self->seen, 0, (size_t)self->n_facts);
    for (Py_ssize_t i = 0; i < n_open; i++)
        if (stack_push(self, &n, open[i]) < 0) goto done;
    while (n) {
        int f = self->stack[--n];
        if (self->seen[f] || facts[f]) continue;
        self->seen[f] = 1;
        int u = self->best[f], a = self->action[u], applicable = 1;
        if (a >= 0 && !self->chosen[a]) { /* a rule (-1) is not counted, its body still followed */
            self->chosen[a] = 1;
            self->chosen_list[count++] = a;
        }
        for (int k = self->pre_start[u]; k < self->pre_start[u + 1]; k++) {
            int g = self->pre[k];
            if (!facts[g]) applicable = 0;
            if (stack_push(self, &n, g) < 0) goto done;
        }
        if (helpful != NULL && a >= 0 && applicable && add_int(helpful, f) < 0) goto done;
    }
    result = count;
    if (plan != NULL)
        for (long i = 0; i < count; i++)
            if (add_int(plan, self->chosen_list[i]) < 0) {
                result = -1;
                break;
            }
done:
    for (long i = 0; i < count; i++) self->chosen[self->chosen_list[i]] = 0;
    if (result < 0 && !PyErr_Occurred()) PyErr_NoMemory();
    return result;
}

static PyObject *Core_evaluate(Core *self, PyObject *args) {
    PyObject *facts_obj, *goals_obj, *helpful = Py_None, *plan = Py_None;
    int kind = 0;
    if (!PyArg_ParseTuple(args, "OO|iOO", &facts_obj, &goals_obj, &kind, &helpful, &plan)) return NULL;
    if (kind < 0 || kind > 2) return PyErr_Format(PyExc_ValueError, "kind %d: 0 (h_add), 1 (h_max) or 2 (h_FF)", kind);
    if ((helpful != Py_None && !PySet_Check(helpful)) || (plan != Py_None && !PySet_Check(plan)))
        return PyErr_Format(PyExc_TypeError, "helpful and plan must be sets or None");
    Py_buffer view;
    if (PyObject_GetBuffer(facts_obj, &view, PyBUF_SIMPLE) < 0) return NULL;
    PyObject *result = NULL, *seq = NULL;
    int *open = NULL;
    if (view.len < self->n_facts) {
        PyErr_Format(PyExc_ValueError, "a state of %zd facts, %d expected", view.len, self->n_facts);
        goto done;
    }
    const unsigned char *facts = view.buf;
    seq = PySequence_Fast(goals_obj, "goals must be a sequence of fact ids");
    if (seq == NULL) goto done;
    Py_ssize_t n_goals = PySequence_Fast_GET_SIZE(seq), n_open = 0;
    open = PyMem_Malloc((size_t)(n_goals ? n_goals : 1) * sizeof(int));
    if (open == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t i = 0; i < n_goals; i++) {
        long g = PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, i));
        if (g == -1 && PyErr_Occurred()) goto done;
        if (g < 0 || g >= self->n_facts) {
            PyErr_Format(PyExc_IndexError, "goal fact %ld out of range", g);
            goto done;
        }
        if (!facts[g]) open[n_open++] = (int)g;
    }
    if (n_open == 0) {
        result = PyFloat_FromDouble(0.0);
        goto done;
    }
    int reached = settle(self, facts, open, n_open, kind == 1);
    if (reached < 0) {
        PyErr_NoMemory();
        goto done;
    }
    if (!reached) {
        result = PyFloat_FromDouble(INFINITY);
        goto done;
    }
    double h = 0.0;
    if (kind == 0) {
        for (Py_ssize_t i = 0; i < n_open; i++) h += self->cost[open[i]];
    } else if (kind == 1) {
        for (Py_ssize_t i = 0; i < n_open; i++)
            if (self->cost[open[i]] > h) h = self->cost[open[i]];
    } else {
        long count = relaxed_plan(self, facts, open, n_open, helpful == Py_None ? NULL : helpful,
                                  plan == Py_None ? NULL : plan);
        if (count < 0) goto done;
        h = (double)count;
    }
    result = PyFloat_FromDouble(h);
done:
    PyMem_Free(open);
    Py_XDECREF(seq);
    PyBuffer_Release(&view);
    return result;
}

/* Whether some unit of action `a` has every precondition in `facts`. */
static int applies(Core *self, const unsigned char *facts, int a) {
    for (int k = self->act_start[a]; k < self->act_start[a + 1]; k++) {
        int u = self->act_units[k], all = 1;
        for (int j = self->pre_start[u]; j < self->pre_start[u + 1]; j++)
            if (!facts[self->pre[j]]) {
                all = 0;
                break;
            }
        if (all) return 1;
    }
    return 0;
}

static PyObject *Core_applicable(Core *self, PyObject *args) {
    PyObject *facts_obj, *actions_obj;
    if (!PyArg_ParseTuple(args, "OO", &facts_obj, &actions_obj)) return NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(facts_obj, &view, PyBUF_SIMPLE) < 0) return NULL;
    PyObject *out = NULL, *it = NULL, *item;
    if (view.len < self->n_facts) {
        PyErr_Format(PyExc_ValueError, "a state of %zd facts, %d expected", view.len, self->n_facts);
        goto done;
    }
    if (!(out = PyList_New(0)) || !(it = PyObject_GetIter(actions_obj))) goto fail;
    while ((item = PyIter_Next(it)) != NULL) {
        long a = PyLong_AsLong(item);
        if (a == -1 && PyErr_Occurred()) {
            Py_DECREF(item);
            goto fail;
        }
        if (a < 0 || a >= self->n_actions) {
            PyErr_Format(PyExc_IndexError, "action %ld out of range", a);
            Py_DECREF(item);
            goto fail;
        }
        int r = applies(self, view.buf, (int)a) ? PyList_Append(out, item) : 0;
        Py_DECREF(item);
        if (r < 0) goto fail;
    }
    if (PyErr_Occurred()) goto fail;
    goto done;
fail:
    Py_CLEAR(out);
done:
    Py_XDECREF(it);
    PyBuffer_Release(&view);
    return out;
}

static PyObject *Core_nbytes(Core *self, PyObject *Py_UNUSED(ignored)) {
    size_t nu = (size_t)self->n_units, nf = (size_t)self->n_facts, na = (size_t)self->n_actions;
    size_t items = (size_t)self->pre_start[nu] + (size_t)self->add_start[nu] + (size_t)self->cons_start[nf];
    size_t ints = items + nu * 5 + 3 + nf + 1 + (size_t)self->n_free + (size_t)self->n_consumed + 2 * na;
    size_t bytes = ints * sizeof(int) + 2 * nu * sizeof(double) + (size_t)self->late_cap * sizeof(int) + nf * (sizeof(double) + sizeof(int) + 3) + na;
    bytes += (size_t)self->heap_cap * sizeof(Entry) + (size_t)self->stack_cap * sizeof(int);
    return PyLong_FromSize_t(bytes);
}

static PyMethodDef Core_methods[] = {
    {"evaluate", (PyCFunction)Core_evaluate, METH_VARARGS,
     "evaluate(facts, goals, kind=0, helpful=None, plan=None) -> float: h_add (0), h_max (1) or h_FF (2)"},
    {"applicable", (PyCFunction)Core_applicable, METH_VARARGS,
     "applicable(facts, actions) -> list[int]: those of `actions` (in their order) with a unit whose"
     " preconditions all hold in `facts`"},
    {"nbytes", (PyCFunction)Core_nbytes, METH_NOARGS, "the bytes the core holds (tables and scratch)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject CoreType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "sinergy.heuristics._relaxed.Core",
    .tp_doc = PyDoc_STR("A ground relaxed task in flat arrays, and h_add / h_max / h_FF on it."),
    .tp_basicsize = sizeof(Core),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Core_init,
    .tp_dealloc = (destructor)Core_dealloc,
    .tp_methods = Core_methods,
};


/* ---- the build: pruning the ground units and laying them out (RelaxedTask._prune and _index) ---- */

/* A new int array of n items (at least one), or NULL with MemoryError. */
static int *ints(Py_ssize_t n) {
    int *out = PyMem_Malloc((size_t)(n > 0 ? n : 1) * sizeof(int));
    if (out == NULL) PyErr_NoMemory();
    return out;
}

static PyObject *as_bytes(const int *xs, Py_ssize_t n) {
    return PyBytes_FromStringAndSize((const char *)xs, n * (Py_ssize_t)sizeof(int));
}

/* The fact ids of a unit's tuple into xs[*k...], checked against n_facts. */
static int unit_facts(PyObject *tuple, int n_facts, int *xs, Py_ssize_t *k) {
    if (!PyTuple_Check(tuple)) {
        PyErr_SetString(PyExc_TypeError, "a unit's facts must be a tuple");
        return -1;
    }
    for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(tuple); i++) {
        long f = PyLong_AsLong(PyTuple_GET_ITEM(tuple, i));
        if (f == -1 && PyErr_Occurred()) return -1;
        if (f < 0 || f >= n_facts) {
            PyErr_Format(PyExc_ValueError, "fact %ld out of range", f);
            return -1;
        }
        xs[(*k)++] = (int)f;
    }
    return 0;
}

typedef struct {
    Py_ssize_t n; /* units */
    int *action, *pre_start, *pre, *add_start, *add;
} Units;

static void units_free(Units *u) {
    PyMem_Free(u->action); PyMem_Free(u->pre_start); PyMem_Free(u->pre);
    PyMem_Free(u->add_start); PyMem_Free(u->add);
}

/* The list of (action, pre tuple, add tuple) as flat arrays. */
static int units_read(PyObject *list, int n_facts, Units *u) {
    Py_ssize_t n = PyList_GET_SIZE(list), n_pre = 0, n_add = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *t = PyList_GET_ITEM(list, i);
        if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != 3 || !PyTuple_Check(PyTuple_GET_ITEM(t, 1)) ||
            !PyTuple_Check(PyTuple_GET_ITEM(t, 2))) {
            PyErr_SetString(PyExc_TypeError, "a unit is (action, precondition tuple, add tuple)");
            return -1;
        }
        n_pre += PyTuple_GET_SIZE(PyTuple_GET_ITEM(t, 1));
        n_add += PyTuple_GET_SIZE(PyTuple_GET_ITEM(t, 2));
    }
    if (n > INT32_MAX || n_pre > INT32_MAX || n_add > INT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "too many units");
        return -1;
    }
    u->n = n;
    if (!(u->action = ints(n)) || !(u->pre_start = ints(n + 1)) || !(u->pre = ints(n_pre)) ||
        !(u->add_start = ints(n + 1)) || !(u->add = ints(n_add)))
        return -1;
    Py_ssize_t kp = 0, ka = 0;
    u->pre_start[0] = u->add_start[0] = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *t = PyList_GET_ITEM(list, i);
        long a = PyLong_AsLong(PyTuple_GET_ITEM(t, 0));
        if (a == -1 && PyErr_Occurred()) return -1;
        if (a < -1 || a > INT32_MAX) {
            PyErr_Format(PyExc_ValueError, "action %ld out of range", a);
            return -1;
        }
        u->action[i] = (int)a;
        if (unit_facts(PyTuple_GET_ITEM(t, 1), n_facts, u->pre, &kp) < 0) return -1;
        if (unit_facts(PyTuple_GET_ITEM(t, 2), n_facts, u->add, &ka) < 0) return -1;
        u->pre_start[i + 1] = (int)kp;
        u->add_start[i + 1] = (int)ka;
    }
    return 0;
}

/* CSR of fact -> the units (in unit order) whose `xs` (pre or add) hold it, among those with
 * `only[u]` (NULL: all), and, with `unreached`, only facts it lacks. */
static int by_fact(const Units *u, const int *start, const int *xs, int n_facts, const unsigned char *only,
                   const unsigned char *unreached, int **out_start, int **out) {
    int *st = PyMem_Calloc((size_t)n_facts + 1, sizeof(int));
    if (st == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t v = 0; v < u->n; v++)
        if (only == NULL || only[v])
            for (int k = start[v]; k < start[v + 1]; k++)
                if (unreached == NULL || !unreached[xs[k]]) st[xs[k] + 1]++;
    for (int f = 0; f < n_facts; f++) st[f + 1] += st[f];
    int *items = ints(st[n_facts]), *next = ints(n_facts);
    if (items == NULL || next == NULL) {
        PyMem_Free(st); PyMem_Free(items); PyMem_Free(next);
        return -1;
    }
    memcpy(next, st, (size_t)n_facts * sizeof(int));
    for (Py_ssize_t v = 0; v < u->n; v++)
        if (only == NULL || only[v])
            for (int k = start[v]; k < start[v + 1]; k++)
                if (unreached == NULL || !unreached[xs[k]]) items[next[xs[k]]++] = (int)v;
    PyMem_Free(next);
    *out_start = st;
    *out = items;
    return 0;
}

/* The units reachable from `reached` (the initial facts; updated to every fact reached) under
 * the delete relaxation: a flag per unit. */
static unsigned char *reachable(const Units *u, int n_facts, unsigned char *reached) {
    unsigned char *ok = PyMem_Calloc((size_t)(u->n ? u->n : 1), 1);
    int *missing = ints(u->n), *queue = ints(u->n), *wst = NULL, *waiting = NULL;
    /* waiting: each fact's units needing it, of the facts the initial state lacks */
    if (ok == NULL || missing == NULL || queue == NULL ||
        by_fact(u, u->pre_start, u->pre, n_facts, NULL, reached, &wst, &waiting) < 0) {
        if (ok == NULL) PyErr_NoMemory();
        PyMem_Free(ok); PyMem_Free(missing); PyMem_Free(queue);
        return NULL;
    }
    Py_ssize_t top = 0;
    for (Py_ssize_t v = 0; v < u->n; v++) {
        int m = 0;
        for (int k = u->pre_start[v]; k < u->pre_start[v + 1]; k++) m += !reached[u->pre[k]];
        missing[v] = m;
        if (!m) queue[top++] = (int)v;
    }
    while (top) {
        int v = queue[--top];
        ok[v] = 1;
        for (int k = u->add_start[v]; k < u->add_start[v + 1]; k++) {
            int f = u->add[k];
            if (reached[f]) continue;
            reached[f] = 1;
            for (int j = wst[f]; j < wst[f + 1]; j++)
                if (--missing[waiting[j]] == 0) queue[top++] = waiting[j];
        }
    }
    PyMem_Free(missing); PyMem_Free(queue); PyMem_Free(wst); PyMem_Free(waiting);
    return ok;
}

/* Of the reachable units (`keep`: their flags, narrowed in place), those relevant to `goals`:
 * adding a goal fact or a precondition of a unit kept, to a fixpoint. */
static int relevant(const Units *u, int n_facts, unsigned char *keep, const int *goals, Py_ssize_t n_goals) {
    int *ast = NULL, *achievers = NULL;
    if (by_fact(u, u->add_start, u->add, n_facts, keep, NULL, &ast, &achievers) < 0) return -1;
    unsigned char *rel = PyMem_Calloc((size_t)(n_facts ? n_facts : 1), 1);
    int *stack = ints((Py_ssize_t)n_facts + n_goals);
    if (rel == NULL || stack == NULL) {
        if (rel == NULL) PyErr_NoMemory();
        PyMem_Free(rel); PyMem_Free(stack); PyMem_Free(ast); PyMem_Free(achievers);
        return -1;
    }
    memset(keep, 0, (size_t)u->n);
    Py_ssize_t top = 0;
    for (Py_ssize_t i = 0; i < n_goals; i++)
        if (!rel[goals[i]]) {
            rel[goals[i]] = 1;
            stack[top++] = goals[i];
        }
    while (top) {
        int f = stack[--top];
        for (int j = ast[f]; j < ast[f + 1]; j++) {
            int v = achievers[j];
            if (keep[v]) continue;
            keep[v] = 1;
            for (int k = u->pre_start[v]; k < u->pre_start[v + 1]; k++)
                if (!rel[u->pre[k]]) {
                    rel[u->pre[k]] = 1;
                    stack[top++] = u->pre[k];
                }
        }
    }
    PyMem_Free(rel); PyMem_Free(stack); PyMem_Free(ast); PyMem_Free(achievers);
    return 0;
}

/* The kept units laid out as RelaxedTask._index lays them out: a tuple of the int32 arrays'
 * bytes (action, pre_start, pre, add_start, add, consumer_start, consumer, free, consumed). */
static PyObject *layout(const Units *u, int n_facts, const unsigned char *keep) {
    Units k = {0};
    PyObject *result = NULL;
    int *cst = NULL, *cons = NULL, *free_units = NULL, *consumed = NULL;
    unsigned char *needed = NULL;
    Py_ssize_t n = 0;
    for (Py_ssize_t v = 0; v < u->n; v++) n += keep[v];
    if (!(k.action = ints(n)) || !(k.pre_start = ints(n + 1)) || !(k.pre = ints(u->pre_start[u->n])) ||
        !(k.add_start = ints(n + 1)) || !(k.add = ints(u->add_start[u->n])) || !(free_units = ints(n)) ||
        !(consumed = ints(n_facts)) || !(needed = PyMem_Calloc((size_t)(n_facts ? n_facts : 1), 1)))
        goto done;
    k.n = n;
    Py_ssize_t i = 0, kp = 0, ka = 0, n_free = 0, n_consumed = 0;
    k.pre_start[0] = k.add_start[0] = 0;
    for (Py_ssize_t v = 0; v < u->n; v++) {
        if (!keep[v]) continue;
        k.action[i] = u->action[v];
        for (int j = u->pre_start[v]; j < u->pre_start[v + 1]; j++) {
            int f = u->pre[j];
            k.pre[kp++] = f;
            if (!needed[f]) {
                needed[f] = 1;
                consumed[n_consumed++] = f;
            }
        }
        for (int j = u->add_start[v]; j < u->add_start[v + 1]; j++) k.add[ka++] = u->add[j];
        if (u->pre_start[v] == u->pre_start[v + 1]) free_units[n_free++] = (int)i;
        k.pre_start[++i] = (int)kp;
        k.add_start[i] = (int)ka;
    }
    if (by_fact(&k, k.pre_start, k.pre, n_facts, NULL, NULL, &cst, &cons) < 0) goto done;
    result = Py_BuildValue("(NNNNNNNNN)", as_bytes(k.action, n), as_bytes(k.pre_start, n + 1), as_bytes(k.pre, kp),
                           as_bytes(k.add_start, n + 1), as_bytes(k.add, ka), as_bytes(cst, (Py_ssize_t)n_facts + 1),
                           as_bytes(cons, cst[n_facts]), as_bytes(free_units, n_free), as_bytes(consumed, n_consumed));
done:
    units_free(&k);
    PyMem_Free(cst); PyMem_Free(cons); PyMem_Free(free_units); PyMem_Free(consumed); PyMem_Free(needed);
    return result;
}

static PyObject *build(PyObject *module, PyObject *args) {
    (void)module;
    PyObject *list, *init_obj, *goals_obj;
    int n_facts;
    if (!PyArg_ParseTuple(args, "O!iOO", &PyList_Type, &list, &n_facts, &init_obj, &goals_obj)) return NULL;
    if (n_facts < 0) return PyErr_Format(PyExc_ValueError, "negative sizes");
    Units u = {0};
    PyObject *result = NULL, *seq = NULL;
    unsigned char *reached = NULL, *keep = NULL;
    int *goals = NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(init_obj, &view, PyBUF_SIMPLE) < 0) return NULL;
    if (view.len != n_facts) {
        PyErr_Format(PyExc_ValueError, "an initial state of %zd facts, %d expected", view.len, n_facts);
        goto done;
    }
    if (!(seq = PySequence_Fast(goals_obj, "goals must be a sequence of fact ids"))) goto done;
    Py_ssize_t n_goals = PySequence_Fast_GET_SIZE(seq);
    if (!(goals = ints(n_goals))) goto done;
    for (Py_ssize_t i = 0; i < n_goals; i++) {
        long g = PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, i));
        if (g == -1 && PyErr_Occurred()) goto done;
        if (g < 0 || g >= n_facts) {
            PyErr_Format(PyExc_IndexError, "goal fact %ld out of range", g);
            goto done;
        }
        goals[i] = (int)g;
    }
    if (units_read(list, n_facts, &u) < 0) goto done;
    if (!(reached = PyMem_Malloc((size_t)(n_facts ? n_facts : 1)))) {
        PyErr_NoMemory();
        goto done;
    }
    for (int f = 0; f < n_facts; f++) reached[f] = ((const unsigned char *)view.buf)[f] != 0;
    if (!(keep = reachable(&u, n_facts, reached))) goto done;
    if (relevant(&u, n_facts, keep, goals, n_goals) < 0) goto done;
    result = layout(&u, n_facts, keep);
done:
    units_free(&u);
    PyMem_Free(reached); PyMem_Free(keep); PyMem_Free(goals);
    Py_XDECREF(seq);
    PyBuffer_Release(&view);
    return result;
}

static PyMethodDef module_methods[] = {
    {"build", (PyCFunction)build, METH_VARARGS,
     "build(units, n_facts, init, goals) -> tuple of 9 bytes: the units (action, pre tuple, add tuple)"
     " reachable from `init` and relevant to `goals`, laid out as int32 arrays (action, pre_start, pre,"
     " add_start, add, consumer_start, consumer, free, consumed)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_relaxed", "The compiled core of sinergy.heuristics.ground.", -1, module_methods,
};

PyMODINIT_FUNC PyInit__relaxed(void) {
    if (PyType_Ready(&CoreType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&CoreType);
    if (PyModule_AddObject(m, "Core", (PyObject *)&CoreType) < 0) {
        Py_DECREF(&CoreType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
