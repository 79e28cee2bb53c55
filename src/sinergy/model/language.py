"""The domain language: concepts, predicates, planning operators, auxiliary functions.

A domain is one ordinary Python file (the paper's Fig. 2, made pythonic and typed)::

    from sinergy import Domain, Object, World

    domain = Domain("briefcase")

    @domain.concept
    class Location(Object): ...

    @domain.concept
    class Thing(Object): ...          # a concept without instances of its own

    @domain.concept("obj")
    class Obj(Thing): ...             # subclassing is the type hierarchy

    @domain.concept
    class Briefcase(Thing): ...

    at = domain.predicate("at", Thing, Location)
    inside = domain.predicate("in", Obj, Briefcase)

    @domain.operator("put-in")
    def put_in(w: World, o: Obj, b: Briefcase) -> bool:
        if w.value(at, o) != w.value(at, b) or w.value(inside, o) is not None:
            return False                  # preconditions fail: nothing changes
        w.add_fact(inside, o, b)          # effects
        return True

A domain may also declare **processes**, changes of the world that happen after every applied
plan step whatever the plan does (e.g. blocks that move along their routes)::

    @domain.process("drift", compile=make_fast_drift)   # compile is optional
    def drift(w: World) -> None:
        ...                               # change facts with w.add_fact / w.delete_fact

and operators that exist only on problems with instances of a concept
(``@domain.operator("wait", needs=Mobile)``).

Objects are integers typed by their concept (a concept class subclasses ``int``); an
operator receives objects of its parameters' concepts and returns ``True`` when it applied,
``False`` when its preconditions failed (it must then have changed nothing). Operators,
auxiliary functions and fitness functions reach the world only through the :class:`World`
methods, so the same domain runs on the fast integer-coded state and on the plain reference
state that re-checks every printed plan.
"""

from __future__ import annotations

import inspect
import re
import signal
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, overload

from ..errors import DomainError, InputError
from .axioms import Axiom, RuleFunction

if TYPE_CHECKING:
    from .problem import Problem

__all__ = [
    "ROOT_TYPE",
    "WORST",
    "Domain",
    "DomainCodeError",
    "FitnessFunction",
    "Levels",
    "Object",
    "Operator",
    "Predicate",
    "Process",
    "Type",
    "World",
    "code_error",
    "fatal",
    "unsatisfied_goals",
]

ROOT_TYPE = "object"
"""PDDL's root type: every concept descends from it."""

_NAME = re.compile(r"^[a-z][a-z0-9_\-]*$")


class DomainCodeError(DomainError):
    """The domain's own code (an operator, a ``candidates`` hook, a fitness function, a process)
    broke its contract or cannot run here: it exited, interrupted, recursed or ran out of memory
    (:func:`fatal`). One line naming the code and its arguments; the run ends with it (exit 2),
    in every phase and in a worker process as in one process."""


FATAL: tuple[type[BaseException], ...] = (SystemExit, KeyboardInterrupt, RecursionError, MemoryError)
"""What domain code raises that ends the run as :class:`DomainCodeError` (not only the program):
``sys.exit()`` and ``KeyboardInterrupt`` are not the domain's to give, and a RecursionError or
MemoryError says its code cannot run within this Python's limits. Any other exception in an
operator's body is the call's failure: the program gets the worst fitness (and the search skips
that action), as in every phase."""


def _by_signal(error: KeyboardInterrupt) -> bool:
    """Whether a KeyboardInterrupt came from a signal (Ctrl-C, SIGTERM, a time limit's timer),
    not from the domain's code: raised in the frame of the Python handler installed for SIGINT,
    SIGTERM or SIGALRM — the command line's and the workers' handlers all raise there. Under
    Python's own SIGINT handler (a library caller's) a Ctrl-C cannot be told from a ``raise``:
    it is taken as the Ctrl-C."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        return True
    tb = error.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    if tb is None:
        return True
    code = tb.tb_frame.f_code
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM):
        handler = signal.getsignal(signum)
        if getattr(getattr(handler, "__func__", handler), "__code__", None) is code:
            return True
    return False


def fatal(error: BaseException) -> bool:
    """Whether ``error``, raised while the domain's code ran, ends the run (see :data:`FATAL`);
    an interrupt by a signal is not the domain's: it goes on up as an interrupt."""
    if not isinstance(error, FATAL):
        return False
    return not (isinstance(error, KeyboardInterrupt) and _by_signal(error))


def code_error(what: str, error: BaseException) -> DomainCodeError:
    """The one-line error for domain code ``what`` (``operator (put-in o1 b1) (file:line)``) that
    raised ``error``."""
    if isinstance(error, SystemExit):
        why = f"called sys.exit({error.code!r}): domain code must return, not end the planner"
    elif isinstance(error, KeyboardInterrupt):
        why = "raised KeyboardInterrupt: domain code must return, not interrupt the planner"
    elif isinstance(error, MemoryError):
        why = "ran out of memory (MemoryError)" + (f": {error}" if str(error) else "")
    else:
        text = str(error).splitlines()[0] if str(error) else ""
        why = f"raised {type(error).__name__}" + (f": {text}" if text else "")
    return DomainCodeError(f"{what} {why}")


class Object(int):
    """Base class of concepts. At run time an object is an ``int`` (its index in the task)."""

    __slots__ = ()


@dataclass(frozen=True, slots=True)
class Type:
    """A concept: ``name`` and the concept it specialises (``None`` only for the root)."""

    name: str
    parent: str | None


FitnessFunction = Callable[["World", Sequence[tuple[int, ...]]], float]
"""``f(world, goals)``: how far the world is from the goals of one predicate (0 = all hold).

``goals`` holds the argument tuples of that predicate's goal facts, e.g. ``[(o1, l2)]``.
"""

WORST = float("inf")
"""The worst fitness: that of a program whose simulation raised (lower is better). Here, in the
domain language, so that ranking programs (:mod:`sinergy.gp.selection`) needs no heuristics."""


@dataclass(frozen=True, slots=True, eq=False)
class Predicate:
    """A predicate with its fitness evaluation function and weight.

    ``fitness`` ``None`` means the default: the number of unsatisfied goals of this
    predicate. ``static`` predicates are never changed by an operator; their facts live in
    a read-only table instead of the state.
    """

    name: str
    params: tuple[str, ...]
    index: int
    fitness: FitnessFunction | None = None
    weight: float = 1.0
    static: bool = False
    # a derived predicate (an axiom's head): its facts are computed from the others after every
    # applied step (sinergy.model.axioms), never written by an operator
    derived: bool = False

    @property
    def arity(self) -> int:
        return len(self.params)

    def __repr__(self) -> str:
        return f"Predicate({self.name}/{self.arity})"


@dataclass(frozen=True, slots=True, eq=False)
class Operator:
    """A planning operator: typed parameters and a body ``body(world, *objects) -> bool``."""

    name: str
    params: tuple[str, ...]
    body: Callable[..., bool]
    index: int
    source: str | None = None  # "file:line" of the definition, for messages
    # compile(task) -> a faster body for that task's integer-coded world (PDDL schemas, a Python
    # domain's own); None: ``body`` runs everywhere
    compile: Compiler | None = None
    # explain(world, *objects) -> why the step does not apply, in words (for validation)
    explain: Callable[..., str] | None = None
    # a concept the operator needs instances of: on problems without any, it does not exist
    # (the encoding leaves it out silently), e.g. the grid domains' ``wait`` needs ``mobile``
    needs: str | None = None
    # candidates(world) -> the argument tuples (object ids, in parameter order) for which the
    # operator may apply in ``world``: at least every one for which it does (applicable binding,
    # sinergy.gp.binding); None: every instantiation is tried, up to a bound
    candidates: Candidates | None = None

    @property
    def arity(self) -> int:
        return len(self.params)

    def __repr__(self) -> str:
        return f"Operator({self.name}/{self.arity})"


ProcessBody = Callable[[Any], None]
"""``f(world) -> None``: what a process does to the world after one applied plan step (a
:class:`World`; a compiled body may take the task's :class:`~sinergy.compile.FastWorld` only)."""

Candidates = Callable[["World"], Iterable[Sequence[int]]]
"""``candidates(world)``: argument tuples an operator may apply to in ``world`` (see
:attr:`Operator.candidates`)."""

Compiler = Callable[[Any], Callable[..., bool]]
"""``compile(task) -> body``: an operator's faster body for one compiled task (a
:class:`~sinergy.compile.Task`, a layer above the model, hence ``Any`` here; ``body(world,
*objects) -> bool`` over the task's :class:`~sinergy.compile.FastWorld`)."""

ProcessCompiler = Callable[[Any], ProcessBody | None]
"""``compile(task) -> body or None``: a process's faster body for one task (a
:class:`~sinergy.compile.Task`; None: it does nothing there)."""


class Levels(Protocol):
    """What the model knows of a domain's levels of abstraction: their names, the top first.
    The levels themselves are :class:`sinergy.solving.hierarchy.Hierarchy`, which attaches
    itself to its domain; the solver's type stays in the solver's layer."""

    @property
    def names(self) -> list[str]: ...


@dataclass(frozen=True, slots=True, eq=False)
class Process:
    """A process: something that changes the world after every applied plan step, whatever
    the plan does (the grid domains' mobile blocks).

    ``body(world)`` runs on any :class:`World`. ``compile(task)``, if given, returns a faster
    body for that task's :class:`~sinergy.compile.FastWorld`, or ``None``: the process does nothing
    on that task (then no operator body is wrapped, so problems without the dynamics run
    exactly as before). Processes run in declaration order, after every operator call that
    returned ``True``; plans hold only applied steps, so time is counted in plan steps.
    """

    name: str
    body: ProcessBody
    index: int
    source: str | None = None
    compile: ProcessCompiler | None = None

    def __repr__(self) -> str:
        return f"Process({self.name})"


class World(ABC):
    """The operations a domain uses on the world state (the paper's add-fact, is-fact, ...).

    Objects are ints; predicates are the :class:`Predicate` handles the domain declared.
    """

    __slots__ = ()

    @abstractmethod
    def is_fact(self, predicate: Predicate, *args: int) -> bool:
        """Whether ``(predicate args...)`` holds."""

    @abstractmethod
    def add_fact(self, predicate: Predicate, *args: int) -> None:
        """Make ``(predicate args...)`` true."""

    @abstractmethod
    def delete_fact(self, predicate: Predicate, *args: int) -> None:
        """Make ``(predicate args...)`` false."""

    @abstractmethod
    def value(self, predicate: Predicate, *args: int) -> int | None:
        """The paper's find-attribute-value: the first ``v`` with ``(predicate args... v)``.

        ``None`` when there is none. ``get-location(o)`` is ``value(at, o)``.
        """

    @abstractmethod
    def values(self, predicate: Predicate, *args: int) -> list[int]:
        """Every ``v`` with ``(predicate args... v)``, in object order."""

    @abstractmethod
    def subjects(self, predicate: Predicate, *rest: int) -> list[int]:
        """Every ``x`` with ``(predicate x rest...)``, in object order (e.g. what is in a briefcase)."""

    @abstractmethod
    def objects(self, concept: type[Object] | str) -> Sequence[int]:
        """The instances of a concept (its subconcepts' included), in task order."""

    @abstractmethod
    def name(self, obj: int) -> str:
        """The name of an object, as written in the problem."""

    @abstractmethod
    def object_named(self, name: str) -> int:
        """The object (id) of a name: a problem object or a domain constant."""

    @abstractmethod
    def number(self, function: str, *args: int) -> float | None:
        """The value of a static numeric function term of the problem (``(= (road-length a b) 7)``)."""

    @abstractmethod
    def add_cost(self, amount: float) -> None:
        """Add to the plan's cost (PDDL action costs: ``(increase (total-cost) amount)``)."""

    def for_all(self, concept: type[Object] | str, function: Callable[..., Any], *args: Any) -> bool:
        """Call ``function(world, x, *args)`` for every instance ``x`` of ``concept``.

        Every call is made (so ``for_all`` can apply an effect to all instances, as in the
        paper's move-briefcase); the result is ``True`` iff every call returned a true value.
        """
        result = True
        for x in self.objects(concept):
            if not function(self, x, *args):
                result = False
        return result

    def exists(self, concept: type[Object] | str, function: Callable[..., Any], *args: Any) -> bool:
        """Whether ``function(world, x, *args)`` is true for some instance ``x`` (stops at the first)."""
        return any(function(self, x, *args) for x in self.objects(concept))


def unsatisfied_goals(world: World, predicate: Predicate, goals: Iterable[tuple[int, ...]]) -> int:
    """The paper's number-of-unsatisfied-goals: goal facts of ``predicate`` that do not hold."""
    return sum(1 for args in goals if not world.is_fact(predicate, *args))


C = TypeVar("C", bound=type[Object])
F = TypeVar("F", bound=Callable[..., bool])


def _pddl_name(python_name: str) -> str:
    return python_name.strip("_").replace("_", "-").lower()


def _where(function: Callable[..., Any]) -> str | None:
    """``file:line`` of a function's definition (its first decorator's line, as tracebacks and
    ``inspect.getsourcelines`` give it), from its code object: reading the source could fail or
    raise anything (a file compiled under another name, edited since, or absent)."""
    code = getattr(inspect.unwrap(function), "__code__", None)
    return None if code is None else f"{code.co_filename}:{code.co_firstlineno}"


@dataclass(eq=False)
class Domain:
    """A planning domain: concepts, predicates and operators, built with decorators.

    The same class holds domains read from PDDL. Names are PDDL names (lowercase, ``-``).
    """

    name: str
    types: dict[str, Type] = field(default_factory=lambda: {ROOT_TYPE: Type(ROOT_TYPE, None)})
    predicates: dict[str, Predicate] = field(default_factory=dict)
    operators: dict[str, Operator] = field(default_factory=dict)
    # processes (:class:`Process`) in declaration order: they run after every applied step
    processes: dict[str, Process] = field(default_factory=dict)
    constants: dict[str, str] = field(default_factory=dict)  # PDDL constants: name -> type
    source: str | None = None
    connectives: tuple[str, ...] = ()  # structural GP functions its programs use (e.g. prog2)
    # problem readers for its own file formats: suffix (".map", ".brnp") -> read(path, domain);
    # other problem files are read as PDDL
    readers: dict[str, Callable[[Path, Domain], Problem]] = field(default_factory=dict)
    # levels of abstraction above this domain (a sinergy.solving.hierarchy.Hierarchy), or None
    hierarchy: Levels | None = None
    # named encodings: name -> options of sinergy.gp.encoding.Encoding; the first is the default.
    # Empty: "paper" (the paper's encoding) and "typed" (typed subtree values), both with
    # ``connectives``.
    encodings: dict[str, dict[str, Any]] = field(default_factory=dict)
    # the argument binding its problems run best with ("paper" or "applicable", sinergy.gp.binding;
    # None: sinergy.gp.binding.DEFAULT_BINDING); --binding overrides it
    binding: str | None = None
    # GP settings its problems run best with (fields of sinergy.gp.settings.Settings, e.g.
    # {"tournament_size": 7}); command-line flags override them (sinergy.gp.settings.layered)
    settings: dict[str, Any] = field(default_factory=dict)
    # PDDL: the static numeric functions (name -> parameter types) action costs read, and
    # whether operators have costs ((increase (total-cost) ...)): then plans are ranked by cost
    functions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    costs: bool = False
    # derived predicates' rules (sinergy.model.axioms.Axiom), in declaration order
    axioms: list[Axiom] = field(default_factory=list)
    _classes: dict[type, str] = field(default_factory=dict, repr=False)

    def _known_encodings(self) -> dict[str, dict[str, Any]]:
        """The declared encodings, or by default ``paper`` and ``typed`` with the connectives
        (:meth:`default_connectives`)."""
        connectives = self.default_connectives()
        return self.encodings or {
            "paper": {"connectives": connectives},
            "typed": {"connectives": connectives, "typed": True},
        }

    def default_connectives(self) -> tuple[str, ...]:
        """The declared connectives; without any, ``prog2`` when no operator takes two
        arguments or more: then the closure has no branching (a program of unary operators is
        one chain, acting on one object), and ``prog2`` joins such chains into longer plans."""
        if self.connectives or any(op.arity >= 2 for op in self.operators.values()):
            return self.connectives
        return ("prog2",)

    def encoding_options(self, name: str | None = None) -> dict[str, Any]:
        """The :class:`~sinergy.gp.encoding.Encoding` options of encoding ``name`` (None: the default)."""
        known = self._known_encodings()
        if name is None:
            return dict(next(iter(known.values())))
        if name not in known:
            raise InputError(f"domain {self.name} has no encoding {name!r} (encodings: {', '.join(known)})")
        return dict(known[name])

    def encoding_names(self) -> list[str]:
        return list(self._known_encodings())

    # -- concepts ---------------------------------------------------------------------
    @overload
    def concept(self, name_or_class: C) -> C: ...

    @overload
    def concept(self, name_or_class: str | None = None) -> Callable[[C], C]: ...

    def concept(self, name_or_class: Any = None) -> Any:
        """Declare a concept (type) from an :class:`Object` subclass.

        ``@domain.concept`` names it after the class in lowercase; ``@domain.concept("obj")``
        gives the name. Its parent is its base class (a concept of this domain) or the root.
        """

        def register(cls: C, name: str | None) -> C:
            if not (isinstance(cls, type) and issubclass(cls, Object)):
                what = cls.__name__ if isinstance(cls, type) else repr(cls)
                raise DomainError(f"concept {what} must be a subclass of sinergy.Object: class {what}(Object)")
            type_name = name or _pddl_name(cls.__name__)
            base = cls.__mro__[1]
            parent = ROOT_TYPE if base is Object else self._classes.get(base)
            if parent is None:
                raise DomainError(
                    f"concept {type_name}: its base class {base.__name__} is not a concept of domain {self.name}"
                )
            self.add_type(type_name, parent)
            self._classes[cls] = type_name
            return cls

        if isinstance(name_or_class, type):
            return register(name_or_class, None)
        return lambda cls: register(cls, name_or_class)

    def add_type(self, name: str, parent: str = ROOT_TYPE) -> Type:
        """Declare a concept by name (what :meth:`concept` and the PDDL reader use)."""
        if not _NAME.match(name):
            raise DomainError(f"concept name {name!r} is not a valid name (lowercase letters, digits, '-', '_')")
        if name in self.types:
            raise DomainError(f"concept {name} is declared twice")
        if parent not in self.types:
            raise DomainError(f"concept {name}: unknown parent concept {parent}")
        t = Type(name, parent)
        self.types[name] = t
        return t

    def type_name(self, concept: type[Object] | str) -> str:
        """The type name of a concept class or name (:class:`Object` itself: the root, any object)."""
        if isinstance(concept, str):
            if concept not in self.types:
                raise DomainError(f"unknown concept {concept} {self._concepts()}")
            return concept
        if concept is Object:
            return ROOT_TYPE
        try:
            return self._classes[concept]
        except (KeyError, TypeError):
            what = concept.__name__ if isinstance(concept, type) else repr(concept)
            raise DomainError(f"{what} is not a concept {self._concepts()}") from None

    def _concepts(self) -> str:
        """``of domain D (its concepts: …)``, for an error naming something that is not one."""
        names = [t for t in self.types if t != ROOT_TYPE]
        return (
            f"of domain {self.name} (its concepts: {', '.join(names) or 'none yet'}; declare one with @domain.concept)"
        )

    def is_subtype(self, name: str, ancestor: str) -> bool:
        """Whether type ``name`` is ``ancestor`` or descends from it."""
        current: str | None = name
        while current is not None:
            if current == ancestor:
                return True
            current = self.types[current].parent
        return False

    # -- predicates -------------------------------------------------------------------
    def predicate(
        self,
        name: str,
        *params: type[Object] | str,
        fitness: FitnessFunction | None = None,
        weight: float = 1.0,
        static: bool = False,
    ) -> Predicate:
        """Declare a predicate over concepts, with its fitness evaluation function and weight."""
        if not _NAME.match(name):
            raise DomainError(f"predicate name {name!r} is not a valid name")
        if name in self.predicates:
            raise DomainError(f"predicate {name} is declared twice")
        if weight < 0:
            raise DomainError(f"predicate {name}: weight must be >= 0, got {weight}")
        types = tuple(self.type_name(p) for p in params)
        p = Predicate(name, types, len(self.predicates), fitness, float(weight), static)
        self.predicates[name] = p
        return p

    # -- operators --------------------------------------------------------------------
    @overload
    def operator(self, name_or_function: F) -> F: ...

    @overload
    def operator(
        self,
        name_or_function: str | None = None,
        *,
        compile: Compiler | None = None,
        needs: type[Object] | str | None = None,
        candidates: Candidates | None = None,
    ) -> Callable[[F], F]: ...

    def operator(
        self,
        name_or_function: Any = None,
        *,
        compile: Compiler | None = None,
        needs: type[Object] | str | None = None,
        candidates: Candidates | None = None,
    ) -> Any:
        """Declare a planning operator from a function ``f(world, arg: Concept, ...) -> bool``.

        The parameters' concepts come from the annotations; the name is the function's with
        ``_`` as ``-`` unless given: ``@domain.operator("put-in")``.

        ``compile``: optionally, ``compile(task)`` returns a faster body with the same
        behaviour for one compiled task (its :class:`~sinergy.compile.FastWorld`: integer fact ids,
        ``world.facts`` a bytearray; see ``task.layout(predicate)``). The simulator runs the
        compiled body; validation and the reference simulator run ``f`` itself, and
        ``tests/test_reference.py`` checks the two agree.

        ``needs``: a concept; the operator exists only for problems with instances of it.

        ``candidates``: optionally, ``candidates(world)`` yields the argument tuples (object ids,
        in parameter order) for which the operator may apply in ``world`` — at least every one
        for which it does. Applicable binding (:mod:`sinergy.gp.binding`) then tries only those
        when a call is refused; without it, it tries every instantiation, up to a bound.
        """

        def register(function: F, name: str | None) -> F:
            op_name = name or _pddl_name(function.__name__)
            parameters = list(inspect.signature(function).parameters.values())
            if not parameters:
                raise DomainError(f"operator {op_name} must take the world as its first parameter")
            annotations = inspect.get_annotations(function)
            types = []
            for parameter in parameters[1:]:
                annotation = annotations.get(parameter.name)
                if annotation is None:
                    raise DomainError(f"operator {op_name}: parameter {parameter.name} has no concept annotation")
                types.append(self._concept_of_annotation(op_name, parameter.name, annotation, function))
            self.add_operator(
                op_name,
                tuple(types),
                function,
                source=_where(function),
                compile=compile,
                needs=needs,
                candidates=candidates,
            )
            return function

        if callable(name_or_function):
            return register(name_or_function, None)
        return lambda function: register(function, name_or_function)

    def _concept_of_annotation(self, op_name: str, param: str, annotation: Any, function: Callable[..., Any]) -> str:
        """The concept an annotation names: a concept class, or its name as a string (also for
        classes defined inside a function, which ``from __future__ import annotations`` hides)."""
        if isinstance(annotation, str):
            by_class_name = {"Object": ROOT_TYPE, **{cls.__name__: t for cls, t in self._classes.items()}}
            if annotation in by_class_name:
                return by_class_name[annotation]
            found = function.__globals__.get(annotation)
            if found is None:
                raise DomainError(
                    f"operator {op_name}: cannot read its parameter types: {param}: {annotation!r} is not a concept"
                    f" {self._concepts()}"
                )
            annotation = found
        if annotation is Object:
            return ROOT_TYPE
        if isinstance(annotation, type) and annotation in self._classes:
            return self._classes[annotation]
        what = annotation.__name__ if isinstance(annotation, type) else repr(annotation)
        raise DomainError(
            f"operator {op_name}: cannot read its parameter types: {param}: {what} is not a concept {self._concepts()}"
        )

    def add_operator(
        self,
        name: str,
        params: tuple[str, ...],
        body: Callable[..., bool],
        *,
        source: str | None = None,
        compile: Compiler | None = None,
        explain: Callable[..., str] | None = None,
        needs: type[Object] | str | None = None,
        candidates: Candidates | None = None,
    ) -> Operator:
        """Declare an operator by name and parameter types (what :meth:`operator` uses).

        ``needs``: a concept the operator needs instances of (see :attr:`Operator.needs`)."""
        if not _NAME.match(name):
            raise DomainError(f"operator name {name!r} is not a valid name")
        if name in self.operators:
            raise DomainError(f"operator {name} is declared twice")
        for t in params:
            if t not in self.types:
                raise DomainError(f"operator {name}: unknown concept {t}")
        needed = None if needs is None else self.type_name(needs)
        if candidates is not None and not callable(candidates):
            raise DomainError(f"operator {name}: candidates must be a function f(world) -> argument tuples")
        op = Operator(name, params, body, len(self.operators), source, compile, explain, needed, candidates)
        self.operators[name] = op
        return op

    # -- derived predicates ---------------------------------------------------------------
    def derived(
        self, name: str, *params: type[Object] | str, rule: RuleFunction | None = None, weight: float = 1.0
    ) -> Any:
        """Declare a derived predicate with its rule ``rule(world, *args) -> bool`` (see
        :mod:`sinergy.model.axioms`): its facts are recomputed after every applied step, never
        written by an operator. As a decorator, it returns the :class:`Predicate` (so the rule
        may read its own predicate, recursively)::

            @domain.derived("above", Block, Block)
            def above(w: World, x: Block, y: Block) -> bool:
                blocks = w.objects(Block)
                return w.is_fact(on, x, y) or any(w.is_fact(on, x, z) and w.is_fact(above, z, y) for z in blocks)

        With ``rule=``, the predicate is declared at once and returned."""
        p = self.predicate(name, *params, weight=weight)
        self.predicates[name] = p = replace(p, derived=True)

        def register(function: RuleFunction) -> Predicate:
            if not callable(function):
                raise DomainError(f"derived predicate {name}: its rule must be a function f(world, *args) -> bool")
            variables = tuple((f"?x{i}", t) for i, t in enumerate(p.params))
            self.axioms.append(Axiom(name, variables, rule=function, source=_where(function)))
            return p

        return register(rule) if rule is not None else register

    # -- processes --------------------------------------------------------------------
    def process(self, name: str, *, compile: ProcessCompiler | None = None) -> Callable[[ProcessBody], ProcessBody]:
        """Declare a process from a function ``f(world) -> None`` run after every applied
        plan step (see :class:`Process`): ``@domain.process("drift", compile=make)``."""

        def register(function: ProcessBody) -> ProcessBody:
            self.add_process(name, function, source=_where(function), compile=compile)
            return function

        return register

    def add_process(
        self,
        name: str,
        body: ProcessBody,
        *,
        source: str | None = None,
        compile: ProcessCompiler | None = None,
    ) -> Process:
        """Declare a process by name (what :meth:`process` uses)."""
        if not _NAME.match(name):
            raise DomainError(f"process name {name!r} is not a valid name")
        if name in self.processes:
            raise DomainError(f"process {name} is declared twice")
        if not callable(body):
            raise DomainError(f"process {name}: its body must be a function f(world) -> None")
        p = Process(name, body, len(self.processes), source, compile)
        self.processes[name] = p
        return p

    def validate(self) -> None:
        """Check that the domain can plan: at least one operator."""
        if not self.operators:
            raise DomainError(f"domain {self.name} defines no operator")
