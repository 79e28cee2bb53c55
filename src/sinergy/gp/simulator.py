"""Simulation: run a program from the initial state and measure the final state.

A program runs post-order (innermost first); each operator call is one plan step whose
arguments are the values its children returned, converted by ``convert_to`` to objects of the
operator's parameter types. An operator whose preconditions fail changes nothing and is not
part of the plan. Fitness is the sum over goal predicates of ``weight × fitness function`` on
the final state (lower is better; 0 when every goal holds).

The hot loop is a value stack over the flat program: no strings, no node objects.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

from ..errors import SinergyWarning
from ..model.language import FATAL, DomainCodeError, code_error, fatal
from .encoding import Encoding
from .fitness import WORST, Fitness
from .heuristics import fitness_of

__all__ = ["WORST", "Checkpoint", "Simulator", "Evaluation", "TraceStep", "Trace", "OperatorError"]

Checkpoint = tuple[int, bytes, tuple[int, ...], int, float]
"""The simulation state before code ``position``: (position, facts, value stack, applied steps, cost)."""


class OperatorError(DomainCodeError):
    """An operator broke the domain contract (returned a non-bool, or changed the world and
    then reported that its preconditions failed, or exited, interrupted, recursed too deep or ran
    out of memory: :func:`sinergy.model.language.fatal`)."""


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The outcome of one program: fitness, whether every goal holds, applied steps, and the
    plan's cost (its length under unit costs)."""

    fitness: float
    solved: bool
    length: int
    raised: bool = False
    cost: float = 0.0


@dataclass(frozen=True, slots=True)
class TraceStep:
    """One operator call of a traced program: the objects it acted on, and whether it applied."""

    code: int
    objects: tuple[int, ...]
    applied: bool


@dataclass(frozen=True, slots=True)
class Trace:
    """What running one program did, call by call."""

    calls: list[tuple[int, tuple[Any, ...]]]  # (operator code, argument values: terminals or typed records)
    steps: list[TraceStep]
    evaluation: Evaluation
    error: str | None = None


class Simulator:
    """Runs programs of one encoding on its task."""

    def __init__(self, encoding: Encoding, *, fitness: str = "goals", compiled: bool = True) -> None:
        """``fitness``: ``goals`` (the predicates' fitness functions; by default unsatisfied goal
        atoms), or ``hadd`` / ``hff`` (PDDL domains: :mod:`sinergy.heuristics`). ``compiled``:
        run the operators' compiled bodies (PDDL schemas, a Python domain's ``compile``), else
        their plain bodies on the same integer-coded world (to measure what compiling gains);
        either way the task's processes run after every applied step (compiled or plain)."""
        self.encoding = encoding
        self.compiled = compiled
        self.task = encoding.task
        self.world = self.task.world()
        self.goal: Fitness = fitness_of(self.task, fitness)
        self._stack: list[Any] = []  # the value stack (the typed calls write their node's value)
        self._turn = [0]  # calls made so far by turn-bound operators
        self._calls = [self._make_call(c) for c in range(encoding.n_ops)]
        # a checkpoint every K codes, K growing with the state so that a population's
        # checkpoints stay small (about 64 state copies' worth per program of K*64 codes)
        self.checkpoint_every = max(16, len(self.task.init) // 64)
        self.n_real_ops = encoding.n_real_ops
        # value-free encodings (no operator takes an object from a GP argument: the robot
        # domains) need no value stack: a program is its operator calls in order, one entry
        # per code, None for connectives and terminals
        self._plain_calls: list[Callable[[], Any] | None] | None = None
        if not encoding.typed and not any(encoding.bound_params[: encoding.n_real_ops]):
            self._plain_calls = [self._calls[c] if c < encoding.n_real_ops else None for c in range(encoding.n_ops)]
            self._plain_calls += [None] * encoding.n_terminals
        self.errors = 0  # programs whose simulation raised
        self.first_error: str | None = None
        # where programs start: the initial state, or the state a committed plan prefix reached
        # (sinergy.gp.growth): (facts, cost, applied steps) — programs then count its steps too
        self.base: tuple[bytes, float, int] | None = None
        self.traced: list[TraceStep] = []  # the steps of the last :meth:`trace`, as far as it went

    def reset(self) -> int:
        """The world back to where programs start (:attr:`base`); returns the steps applied to get there."""
        if self.base is None:
            self.world.reset()
            return 0
        facts, cost, length = self.base
        self.world.reset(facts, cost)
        return length

    def best_point(self, plan: Sequence[tuple[int, tuple[int, ...]]]) -> tuple[int, bytes, float, float]:
        """Where along ``plan`` (applied steps from where programs start) the fitness is lowest,
        the first such point: (steps kept, state, cost, fitness)."""
        world, goal, task, ops = self.world, self.goal, self.task, self.encoding.operators
        self.reset()
        best = (0, bytes(world.facts), world.cost, goal.evaluate(world)[0])
        for i, (code, objects) in enumerate(plan, 1):
            try:
                task.body(ops[code])(world, *objects)
            except BaseException as error:  # it applied before: a failure now is the domain's
                self.call_failed(code, objects, error)
                raise self.replay_error(code, objects, error) from None
            f = goal.evaluate(world)[0]
            if f < best[3]:
                best = (i, bytes(world.facts), world.cost, f)
        return best

    def _make_call(self, code: int) -> Callable[..., Any]:
        """The compiled call of ``code``: takes its GP argument values, binds the operator's
        parameters (:meth:`Encoding.bind`), runs it and returns its verdict."""
        enc = self.encoding
        op = enc.operators[code]
        body = self.task.body(op) if self.compiled else self.task.plain_body(op)
        if enc.is_connective(code):
            return body  # called with the argument values alone: no world, no conversion
        world = self.world
        ranges = enc.param_ranges[code]
        if (enc.typed and ranges) or enc.rebinding[code] is not None:
            return self._bound_call(code, body)
        if enc.turn_bound[code]:
            turn = self._turn
            tlo, tn = enc.turn_range
            if not ranges:

                def turn_only(*_: int) -> Any:
                    i = turn[0]
                    turn[0] = i + 1
                    return body(world, tlo + i % tn)

                return turn_only

            def turn_call(*values: int) -> Any:
                i = turn[0]
                turn[0] = i + 1
                return body(world, tlo + i % tn, *(lo + v % n for (lo, n), v in zip(ranges, values)))

            return turn_call
        k = len(ranges)
        if k == 0:
            # the arguments (binary and chain compositions) ran before: nothing to bind
            return partial(body, world) if enc.arity[code] == 0 else lambda *_: body(world)
        if k == 1 and enc.arity[code] == 1:
            ((lo0, n0),) = ranges
            return lambda a: body(world, lo0 + a % n0)
        if k == 2 and enc.arity[code] == 2:
            (lo0, n0), (lo1, n1) = ranges
            return lambda a, b: body(world, lo0 + a % n0, lo1 + b % n1)
        if k == 3 and enc.arity[code] == 3:
            (lo0, n0), (lo1, n1), (lo2, n2) = ranges
            return lambda a, b, c: body(world, lo0 + a % n0, lo1 + b % n1, lo2 + c % n2)
        return lambda *vs: body(world, *(lo + v % n for (lo, n), v in zip(ranges, vs)))

    def _bound_call(self, code: int, body: Callable[..., Any]) -> Callable[..., Any]:
        """A call that binds its objects with :meth:`Encoding.bind`: in the typed encoding it
        also replaces its node's value on the stack; under applicable binding
        (:mod:`sinergy.gp.binding`), refused on the objects its values give (and having changed
        nothing, as the trace requires too), it is bound to an applicable instantiation if there
        is one."""
        enc, world, stack, turn = self.encoding, self.world, self._stack, self._turn
        bound = enc.turn_bound[code]
        typed = enc.typed
        binding = enc.rebinding[code]
        rebind = binding.fast(world, body) if binding is not None else None

        def call(*values: Any) -> Any:
            objects = enc.bind(code, values, turn[0])
            turn[0] += bound
            before = world.changes
            r = body(world, *objects)
            if r is False and rebind is not None and world.changes == before:
                found = rebind(objects)
                if found is not None:
                    objects, r = found, True
            if typed:
                stack[-1] = enc.node_value(code, values, objects)
            return r

        return call

    def evaluate(
        self,
        program: Sequence[int],
        *,
        resume: Checkpoint | None = None,
        checkpoints: list[Checkpoint] | None = None,
    ) -> Evaluation:
        """Run ``program`` from where programs start (the initial state, or :attr:`base`); the
        fast path, without a trace.

        Incremental evaluation: with ``checkpoints`` (a list), the state before every
        ``checkpoint_every``-th code is appended to it as ``(position, facts, stack, length)``;
        ``resume`` starts from such a checkpoint of a program with the same prefix (a crossover
        child shares its parent's codes before the replaced subtree).
        """
        world = self.world
        stack = self._stack
        if resume is None:
            length = self.reset()
            pos = 0
            stack.clear()
            self._turn[0] = 0
        else:
            pos, facts, saved, length, cost = resume
            world.reset(facts, cost)
            stack[:] = saved
            if self.encoding.turns is not None:
                bound = self.encoding.turn_bound
                self._turn[0] = sum(1 for c in program[:pos] if c < self.n_real_ops and bound[c])
        n_ops = self.encoding.n_ops
        n_real = self.n_real_ops
        arity = self.encoding.arity
        calls = self._calls
        push = stack.append
        pop = stack.pop
        changes = 0
        n = len(program)
        every = self.checkpoint_every if checkpoints is not None else n
        if self._plain_calls is not None:
            return self._evaluate_plain(program, pos, length, every, checkpoints)
        try:
            while pos < n:
                end = min(pos + every, n)
                for c in program[pos:end] if pos or end < n else program:
                    if c >= n_ops:
                        push(c - n_ops)
                        continue
                    k = arity[c]
                    if c >= n_real:  # a connective: its arguments ran, its value is the first's
                        del stack[len(stack) - k + 1 :]
                        continue
                    if k == 2:
                        b = pop()
                        r = calls[c](stack[-1], b)
                    elif k == 1:
                        r = calls[c](stack[-1])
                    elif k == 0:
                        r = calls[c]()
                        push(0)
                    else:
                        args = stack[len(stack) - k :]
                        del stack[len(stack) - k + 1 :]
                        r = calls[c](*args)
                    if r is True:
                        length += 1
                        changes = world.changes
                    elif r is not False or world.changes != changes:
                        raise self._contract_error(program)
                pos = end
                if checkpoints is not None and pos < n:
                    checkpoints.append((pos, bytes(world.facts), tuple(stack), length, world.cost))
        except DomainCodeError:
            raise
        except FATAL as error:  # one try around the whole program: a call costs nothing more
            raise self._fatal(program, error) from None
        except Exception:
            return self._raised(program)
        return self._measure(length)

    def _evaluate_plain(
        self, program: Sequence[int], pos: int, length: int, every: int, checkpoints: list[Checkpoint] | None
    ) -> Evaluation:
        """:meth:`evaluate` for a value-free encoding: the calls in program order, no stack.

        Deliberately a second copy of :meth:`evaluate`'s loop (the checkpoints, the contract
        check): it is the hot loop of the robot domains, which need no value stack, and folding
        the two into one loop would put the stack's branches back on every code."""
        world = self.world
        calls = self._plain_calls
        assert calls is not None
        changes = world.changes
        n = len(program)
        try:
            while pos < n:
                end = min(pos + every, n)
                for c in program[pos:end] if pos or end < n else program:
                    call = calls[c]
                    if call is None:
                        continue
                    r = call()
                    if r is True:
                        length += 1
                        changes = world.changes
                    elif r is not False or world.changes != changes:
                        raise self._contract_error(program)
                pos = end
                if checkpoints is not None and pos < n:
                    checkpoints.append((pos, bytes(world.facts), (), length, world.cost))
        except DomainCodeError:
            raise
        except FATAL as error:  # one try around the whole program: a call costs nothing more
            raise self._fatal(program, error) from None
        except Exception:
            return self._raised(program)
        return self._measure(length)

    def _measure(self, length: int) -> Evaluation:
        """The evaluation of the world as a program of ``length`` applied steps left it."""
        world = self.world
        fitness, solved = self.goal.evaluate(world)
        return Evaluation(fitness, solved, length, cost=world.cost if self.task.has_costs else length)

    def _contract_error(self, program: Sequence[int]) -> OperatorError:
        trace = self.trace(program)
        return OperatorError(trace.error or "operator broke the domain contract")

    def _fatal(self, program: Sequence[int], error: BaseException) -> BaseException:
        """What ends the run when an operator of ``program`` raised ``error`` (:data:`FATAL`): the
        interrupt itself when a signal raised it, else the domain's error, naming the call
        (found by tracing the program again)."""
        if not fatal(error):
            return error
        self.trace(program)  # raises the DomainCodeError naming the call if it raises again
        return code_error(f"an operator of program {self.encoding.program_text(program)}", error)

    def call_failed(self, code: int, objects: Sequence[int], error: BaseException) -> None:
        """An operator call made outside a program (local search's successors, a replayed plan)
        raised ``error``: a :data:`FATAL` error ends the run (:class:`OperatorError` naming the
        call), an interrupt goes on up, any other exception is that call's failure (it is not
        applied), said once, as a program's in :meth:`evaluate`."""
        if isinstance(error, DomainCodeError) or not isinstance(error, Exception) and not fatal(error):
            raise error
        what = self.encoding.call_text(code, objects)
        if fatal(error):
            raise OperatorError(code_error(what, error).message) from None
        self.errors += 1
        if self.first_error is None:
            self.first_error = f"{what} raised {type(error).__name__}: {error}"
            warnings.warn(
                f"{self.first_error}; programs whose simulation raises get the worst fitness",
                SinergyWarning,
                stacklevel=2,
            )

    def replay_error(self, code: int, objects: Sequence[int], error: BaseException) -> OperatorError:
        """A step replayed in a state where it applied before raised ``error`` (an operator
        with hidden state): the domain's contract broken."""
        return OperatorError(
            f"{self.encoding.call_text(code, objects)} raised {type(error).__name__} on a step it had applied in"
            " the same state: an operator must do the same in the same state"
        )

    def _raised(self, program: Sequence[int]) -> Evaluation:
        self.errors += 1
        if self.first_error is None:
            self.first_error = self.trace(program).error
            warnings.warn(
                f"{self.first_error}; programs whose simulation raises get the worst fitness",
                SinergyWarning,
                stacklevel=2,
            )
        return Evaluation(WORST, False, 0, raised=True)

    def trace(self, program: Sequence[int]) -> Trace:
        """Run ``program`` recording every call and step (the slow path, for output); from where
        programs start (the steps before :attr:`base` count in its evaluation's length, and are
        not in its steps)."""
        enc = self.encoding
        world = self.world
        length = self.reset()
        stack: list[Any] = []
        calls: list[tuple[int, tuple[Any, ...]]] = []
        steps: list[TraceStep] = []
        self.traced = steps  # the steps so far, for a caller that cuts the trace short (a watchdog)
        turn = 0
        for c in program:
            k = enc.code_arity(c)
            if c >= enc.n_ops:
                stack.append(c - enc.n_ops)
                continue
            values = tuple(stack[len(stack) - k :])
            del stack[len(stack) - k :]
            if enc.is_connective(c):
                stack.append(values[0])
                continue
            objects = enc.bind(c, values, turn)
            turn += enc.turn_bound[c]
            calls.append((c, values))
            before = world.changes
            op = enc.operators[c]
            body = self.task.body(op)
            binding = enc.rebinding[c]
            try:
                r = body(world, *objects)
                if r is False and binding is not None and world.changes == before:
                    found = binding.rebind(world, body, objects, fast=True)
                    if found is not None:
                        objects, r = found, True
            except DomainCodeError:
                raise
            except BaseException as error:
                objects = getattr(error, "sinergy_objects", objects)  # rebound: the call that raised
                if fatal(error):
                    raise OperatorError(code_error(enc.call_text(c, objects), error).message) from None
                if not isinstance(error, Exception):
                    raise  # an interrupt (a signal, the time limit's timer)
                message = f"{enc.call_text(c, objects)} raised {type(error).__name__}: {error}"
                return Trace(calls, steps, Evaluation(WORST, False, length, raised=True), message)
            stack.append(enc.node_value(c, values, objects))
            if r is True:
                length += 1
                steps.append(TraceStep(c, objects, True))
            elif r is False:
                if world.changes != before:
                    raise OperatorError(
                        f"operator {enc.action_text(c, objects)}{f' ({op.source})' if op.source else ''} changed the"
                        " world but returned False; an operator whose preconditions fail must change nothing"
                    )
                steps.append(TraceStep(c, objects, False))
            else:
                raise OperatorError(
                    f"operator {op.name}{f' ({op.source})' if op.source else ''} returned {r!r}:"
                    " it must return True when it applied and False when its preconditions failed"
                )
        fitness, solved = self.goal.evaluate(world)
        cost = world.cost if self.task.has_costs else length
        return Trace(calls, steps, Evaluation(fitness, solved, length, cost=cost))

    def plan(self, program: Sequence[int]) -> list[tuple[int, tuple[int, ...]]]:
        """The linear plan of ``program``: its applied steps as (operator code, objects)."""
        return [(s.code, s.objects) for s in self.trace(program).steps if s.applied]

    def actions(self, program: Sequence[int]) -> list[tuple[str, tuple[str, ...]]]:
        """The linear plan of ``program`` by name: ``[("put-in", ("o1", "b1")), ...]``."""
        names = self.task.names
        return [(self.encoding.operators[c].name, tuple(names[o] for o in objs)) for c, objs in self.plan(program)]
