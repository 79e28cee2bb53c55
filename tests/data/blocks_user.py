"""Blocksworld with a hand, written the way the README's "Writing a domain" teaches: operators
with typed parameters and plain World calls, no compile hooks, no candidates hooks, no fitness of
its own (the goal count). ``blocks-user.pddl`` is its PDDL twin (for Fast Downward).
"""

from sinergy import Domain, Object, World

domain = Domain("blocks-user")


@domain.concept
class Block(Object): ...


on = domain.predicate("on", Block, Block)
ontable = domain.predicate("ontable", Block)
clear = domain.predicate("clear", Block)
holding = domain.predicate("holding", Block)
handempty = domain.predicate("handempty")


@domain.operator("pick-up")
def pick_up(w: World, b: Block) -> bool:
    if not (w.is_fact(clear, b) and w.is_fact(ontable, b) and w.is_fact(handempty)):
        return False
    w.delete_fact(clear, b)
    w.delete_fact(ontable, b)
    w.delete_fact(handempty)
    w.add_fact(holding, b)
    return True


@domain.operator("put-down")
def put_down(w: World, b: Block) -> bool:
    if not w.is_fact(holding, b):
        return False
    w.delete_fact(holding, b)
    w.add_fact(clear, b)
    w.add_fact(handempty)
    w.add_fact(ontable, b)
    return True


@domain.operator
def stack(w: World, b: Block, under: Block) -> bool:
    if not (w.is_fact(holding, b) and w.is_fact(clear, under)):
        return False
    w.delete_fact(holding, b)
    w.delete_fact(clear, under)
    w.add_fact(clear, b)
    w.add_fact(handempty)
    w.add_fact(on, b, under)
    return True


@domain.operator
def unstack(w: World, b: Block, under: Block) -> bool:
    if not (w.is_fact(on, b, under) and w.is_fact(clear, b) and w.is_fact(handempty)):
        return False
    w.delete_fact(on, b, under)
    w.delete_fact(clear, b)
    w.delete_fact(handempty)
    w.add_fact(holding, b)
    w.add_fact(clear, under)
    return True
