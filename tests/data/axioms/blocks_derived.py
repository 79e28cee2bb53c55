"""Blocksworld as a Python domain whose ``clear``, ``handempty`` and ``above`` are derived
predicates (``Domain.derived``): rules are plain functions of the world, evaluated after every
applied step in declaration order, each to its fixpoint (``above`` reads itself: the transitive
closure of ``on``). Problems are the PDDL ones beside it (blocks-4.pddl, blocks-6.pddl)."""

from sinergy import Domain, Object, World

domain = Domain("blocks-derived")


@domain.concept
class Block(Object): ...


on = domain.predicate("on", Block, Block)
ontable = domain.predicate("ontable", Block)
holding = domain.predicate("holding", Block)


@domain.derived("clear", Block)
def clear(w: World, x: Block) -> bool:
    return not w.is_fact(holding, x) and not any(w.is_fact(on, y, x) for y in w.objects(Block))


@domain.derived("handempty")
def handempty(w: World) -> bool:
    return not any(w.is_fact(holding, x) for x in w.objects(Block))


@domain.derived("above", Block, Block)
def above(w: World, x: Block, y: Block) -> bool:
    return w.is_fact(on, x, y) or any(w.is_fact(on, x, z) and w.is_fact(above, z, y) for z in w.objects(Block))


@domain.operator("pick-up")
def pick_up(w: World, x: Block) -> bool:
    if not (w.is_fact(clear, x) and w.is_fact(ontable, x) and w.is_fact(handempty)):
        return False
    w.delete_fact(ontable, x)
    w.add_fact(holding, x)
    return True


@domain.operator("put-down")
def put_down(w: World, x: Block) -> bool:
    if not w.is_fact(holding, x):
        return False
    w.delete_fact(holding, x)
    w.add_fact(ontable, x)
    return True


@domain.operator
def stack(w: World, x: Block, y: Block) -> bool:
    if x == y or not (w.is_fact(holding, x) and w.is_fact(clear, y)):
        return False
    w.delete_fact(holding, x)
    w.add_fact(on, x, y)
    return True


@domain.operator
def unstack(w: World, x: Block, y: Block) -> bool:
    if not (w.is_fact(on, x, y) and w.is_fact(clear, x) and w.is_fact(handempty)):
        return False
    w.delete_fact(on, x, y)
    w.add_fact(holding, x)
    return True
