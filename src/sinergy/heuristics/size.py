"""How large a ground relaxed task would be, estimated without grounding it.

``--fitness auto`` tries the ground h_FF (:class:`~sinergy.heuristics.ground.RelaxedTask`) and
turns to the lifted relaxation when the ground one passes its cap; but the ground build finds
that out only by enumerating some 600,000 bindings first (3-10 s on the hard-to-ground
logistics and blocksworld tasks, the whole time spent before the search begins).
:func:`estimated_units` counts, per action schema, the parameter bindings that the schema's
types and its top-level positive static atoms allow — the bindings the ground build would
instantiate, one unit each for a STRIPS schema — by variable elimination over the static
facts (a join and a sum per parameter), not by enumerating them: on logistics with 1,000
locations in one city it counts drive-truck's 1,000,000 bindings from three 1,000-row tables.

It is an estimate, not a bound either way: negative static atoms and ``=`` are not counted
(the ground build's count is at most a few per cent lower on the domains seen: ``(not (= ?x
?y))`` removes one binding in ``n``), and a schema with disjunctions or conditional effects may
give more units than bindings. So the pre-test refuses only what the estimate puts past the cap
(:func:`too_large`); anything it lets through is built and may still be refused by the build.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Callable, Sequence

from ..compile.interpret import Interpreted
from ..compile.task import Task
from ..model.formulas import Atom, conjuncts, nnf
from ..model.schema import EQUALITY, EffectForAll, Literal, Schema, When, members

__all__ = ["MAX_FACTOR", "bounded_units", "estimated_units", "held_units", "too_large"]

MAX_FACTOR = 2_000_000
"""The most rows an intermediate table of the count may hold; past it the estimate gives up
(None: the ground build decides, as before)."""

Factor = tuple[tuple[str, ...], dict[tuple[int, ...], int]]


class _GiveUp(Exception):
    pass


def estimated_units(task: Task, limit: int | None = None) -> int | None:
    """The estimated number of units of ``task``'s ground relaxed task (the sum over action
    schemas that add something of their statically allowed bindings); stops counting once past
    ``limit``. None when an operator is not a PDDL schema or a count would need a table past
    :data:`MAX_FACTOR` rows."""
    total = 0
    static: dict[str, list[tuple[int, ...]]] | None = None
    for op in task.operators:
        if not isinstance(op.body, Interpreted):
            return None
        schema = op.body.schema
        if not _adds(schema.effects):
            continue
        if static is None:  # once for all schemas (rnp-8: 39,600 static facts, 8 schemas)
            static = _static_index(task)
        try:
            total += _bindings(task, schema, static)
        except _GiveUp:
            return None
        if limit is not None and total > limit:
            break
    return total


_HELD = "_sinergy_estimated_units"
_BOUND = "_sinergy_bounded_units"


def bounded_units(task: Task) -> int | None:
    """An upper bound of :func:`estimated_units` (None where that is None for want of PDDL
    schemas), read off the task's static index without a join: a schema's bindings are at most
    the product, parameter group by parameter group, of the extensions each step allows — a
    static atom binding all its variables has as many as its facts, one binding a single variable
    at most the largest group of its facts agreeing on the other arguments
    (:meth:`~sinergy.compile.task.StaticIndex.fan_out`: 1 for a grid's ``(north ?x ?y)`` once
    ``?x`` is bound), a parameter no atom binds its type's objects. Where it is within a limit the
    count is too, and :func:`held_units` need not count (on rnp-8, 79,200 against the count's
    78,800, in a hundredth of its time)."""
    total = 0
    for op in task.operators:
        if not isinstance(op.body, Interpreted):
            return None
        schema = op.body.schema
        if _adds(schema.effects):
            total += _bound(task, schema)
    return total


def _bound(task: Task, schema: Schema) -> int:
    """:func:`bounded_units`'s bound of one schema's bindings: greedily, the step of the fewest
    extensions next (ties: the one binding the most parameters)."""
    params = dict(schema.params)
    index = task.static_index
    atoms = [
        a
        for a, positive in conjuncts(nnf(schema.precondition, True))
        if positive
        and a.predicate != EQUALITY
        and task.domain.predicates[a.predicate].static
        and all(x in params for x in a.args if x.startswith("?"))
    ]
    bound, done = 1, set[str]()
    while len(done) < len(params):
        steps: list[tuple[int, int, tuple[str, ...]]] = [
            (_objects(task, t), 1, (v,)) for v, t in params.items() if v not in done
        ]
        for a in atoms:
            free = [i for i, x in enumerate(a.args) if x.startswith("?") and x not in done]
            names = {a.args[i] for i in free}
            if not free or len(names) < len(free):
                continue  # nothing left to bind, or a variable repeated (the type's bound holds)
            n = index.fan_out(a.predicate, free[0]) if len(free) == 1 else len(index.rows(a.predicate))
            steps.append((n, len(free), tuple(names)))
        n, _, bound_now = min(steps, key=lambda s: (s[0], -s[1]))
        bound *= n
        if not bound:
            return 0
        done.update(bound_now)
    return bound


def _objects(task: Task, type_name: str) -> int:
    return sum(task.count(t) for t in members(task.domain, type_name))


def held_units(task: Task, limit: int | None) -> int | None:
    """:func:`estimated_units` of ``task`` and ``limit``, counted once per task where one count
    answers the question: kept on the task, a count that finished (it stayed within its limit)
    answers every limit, and one that stopped past its limit answers every smaller limit (its
    total is past those too). Each island's simulator and ``auto``'s choice of search ask it, at
    different limits, before the workers start (on rnp-8 each count took a quarter of the time
    to the first plan). Where :func:`bounded_units` (kept on the task too) is within ``limit``,
    that bound is the answer and nothing is counted: the callers ask only whether the count
    passes the limit, and it does not."""
    held: dict[int, tuple[int | None, int | None]] = vars(task).setdefault(_HELD, {})
    count = held.get(MAX_FACTOR)  # a count is one of that table bound
    if count is not None:
        used, total = count
        if total is None:  # it gave up: so would any count that goes as far (a larger limit)
            if used is None or (limit is not None and limit >= used):
                return None
        elif used is None or total <= used:
            return total  # it finished: it answers every limit
        elif limit is not None and limit <= used:
            return total  # it stopped past ``used``: past ``limit`` too
    if limit is not None:
        bound = vars(task).get(_BOUND, False)
        if bound is False:
            bound = vars(task)[_BOUND] = bounded_units(task)
        if bound is not None and bound <= limit:
            return bound  # the count is at most the bound: within the limit too
    total = estimated_units(task, limit)
    held[MAX_FACTOR] = (limit, total)
    return total


def too_large(task: Task, max_units: int) -> int | None:
    """The estimate (:func:`held_units`) when it passes ``max_units``, else None."""
    n = held_units(task, max_units)
    return n if n is not None and n > max_units else None


def _adds(effects: Sequence[object]) -> bool:
    for e in effects:
        if isinstance(e, Literal) and e.positive:
            return True
        if isinstance(e, When | EffectForAll) and _adds(e.effects):
            return True
    return False


def _domain(task: Task, type_name: str) -> dict[tuple[int, ...], int]:
    out: dict[tuple[int, ...], int] = {}
    for t in members(task.domain, type_name):
        lo, hi = task.type_range[t]
        for o in range(lo, hi):
            out[(o,)] = 1
    return out


def _static_factor(task: Task, a: Atom, static: dict[str, list[tuple[int, ...]]]) -> Factor:
    """The bindings of ``a``'s variables its static facts allow (constants and a variable
    repeated in the atom tested), each once."""
    ids = task.object_id
    scope = tuple(dict.fromkeys(x for x in a.args if x.startswith("?")))
    if len(scope) == len(a.args):  # distinct variables only: every fact is a row (at C speed)
        return scope, dict.fromkeys(static.get(a.predicate, ()), 1)
    rows: dict[tuple[int, ...], int] = {}
    for fact in static.get(a.predicate, ()):
        env: dict[str, int] = {}
        for x, o in zip(a.args, fact):
            if not x.startswith("?"):
                if ids.get(x) != o:
                    break
            elif env.setdefault(x, o) != o:
                break
        else:
            rows[tuple(env[v] for v in scope)] = 1
    return scope, rows


def _static_index(task: Task) -> dict[str, list[tuple[int, ...]]]:
    """``task``'s static facts by predicate, as object ids (the task's static index's, which the
    ground build reads too)."""
    return task.static_index.by_predicate()


def _bindings(task: Task, schema: Schema, static: dict[str, list[tuple[int, ...]]]) -> int:
    """The bindings of ``schema``'s parameters its types and top-level positive static atoms
    (``static``: :func:`_static_index`) allow, counted by variable elimination."""
    factors: list[Factor] = [((v,), _domain(task, t)) for v, t in schema.params]
    params = {v for v, _ in schema.params}
    for a, positive in conjuncts(nnf(schema.precondition, True)):
        if not positive or a.predicate == EQUALITY or not task.domain.predicates[a.predicate].static:
            continue
        if not all(x in params for x in a.args if x.startswith("?")):
            continue  # a quantified variable (not expected at the top level)
        factors.append(_static_factor(task, a, static))
    scalar = 1
    remaining = [v for v, _ in schema.params]
    while remaining:
        v = min(remaining, key=functools.partial(_width, factors=factors))  # the fewest variables joined
        remaining.remove(v)
        mine = sorted((f for f in factors if v in f[0]), key=lambda f: len(f[1]))
        factors = [f for f in factors if v not in f[0]]
        joined = mine[0]
        for f in mine[1:]:
            joined = _join(joined, f)
        summed = _sum_out(joined, v)
        if summed[0]:
            factors.append(summed)
        else:
            scalar *= sum(summed[1].values())
            if not scalar:
                return 0
    for _, rows in factors:
        scalar *= sum(rows.values())
    return scalar


def _width(v: str, factors: list[Factor]) -> int:
    return len({x for scope, _ in factors if v in scope for x in scope})


def _tuples(indexes: Sequence[int]) -> Callable[[tuple[int, ...]], tuple[int, ...]]:
    """The function that picks ``indexes`` of a row, as a tuple (``itemgetter``, at C speed)."""
    if not indexes:
        return lambda key: ()
    if len(indexes) == 1:
        i = indexes[0]
        return lambda key: (key[i],)
    return operator.itemgetter(*indexes)


def _join(a: Factor, b: Factor) -> Factor:
    (sa, ra), (sb, rb) = a, b
    shared = [v for v in sb if v in sa]
    rest = [i for i, v in enumerate(sb) if v not in sa]
    pick_a = _tuples([sa.index(v) for v in shared])
    if not rest and all(c == 1 for c in rb.values()):  # ``b`` a filter (a type's objects, say): keep a's rows in it
        if len(shared) == len(sb) == 1:
            i = sa.index(shared[0])
            return sa, {key: count for key, count in ra.items() if (key[i],) in rb}
        return sa, {key: count for key, count in ra.items() if pick_a(key) in rb}
    pick_b, pick_rest = _tuples([sb.index(v) for v in shared]), _tuples(rest)
    index: dict[tuple[int, ...], list[tuple[tuple[int, ...], int]]] = {}
    for key, count in rb.items():
        index.setdefault(pick_b(key), []).append((pick_rest(key), count))
    out: dict[tuple[int, ...], int] = {}
    for key, count in ra.items():
        for extra, other in index.get(pick_a(key), ()):
            out[key + extra] = count * other
        if len(out) > MAX_FACTOR:
            raise _GiveUp
    return (*sa, *(sb[i] for i in rest)), out


def _sum_out(f: Factor, v: str) -> Factor:
    scope, rows = f
    i = scope.index(v)
    out: dict[tuple[int, ...], int] = {}
    for key, count in rows.items():
        k = key[:i] + key[i + 1 :]
        out[k] = out.get(k, 0) + count
    return scope[:i] + scope[i + 1 :], out
