"""Blocksworld with a hand: the README's "Writing a domain" example (sinergy solve blocks BLOCKS-6)."""

from sinergy import Domain, Object, World

domain = Domain("blocks")  # `sinergy solve` uses the Domain named `domain`


@domain.concept  # a concept is a class; its PDDL type name is "block"
class Block(Object): ...


on = domain.predicate("on", Block, Block)  # (on b1 b2): b1 sits on b2
ontable = domain.predicate("ontable", Block)
clear = domain.predicate("clear", Block)
holding = domain.predicate("holding", Block)
handempty = domain.predicate("handempty")  # zero arguments: w.is_fact(handempty)


@domain.operator("pick-up")  # the name in plans, (pick-up b1); without it: pick_up -> pick-up
def pick_up(w: World, b: Block) -> bool:
    if not (w.is_fact(clear, b) and w.is_fact(ontable, b) and w.is_fact(handempty)):
        return False  # preconditions fail: change nothing, return False
    w.delete_fact(clear, b)
    w.delete_fact(ontable, b)
    w.delete_fact(handempty)
    w.add_fact(holding, b)
    return True  # applied


@domain.operator("put-down")
def put_down(w: World, b: Block) -> bool:
    if not w.is_fact(holding, b):
        return False
    w.delete_fact(holding, b)
    w.add_fact(clear, b)
    w.add_fact(ontable, b)
    w.add_fact(handempty)
    return True


@domain.operator  # named after the function: (stack b1 b2)
def stack(w: World, b: Block, under: Block) -> bool:
    if b == under:  # one object may bind both parameters: (stack b1 b1) must be refused
        return False
    if not (w.is_fact(holding, b) and w.is_fact(clear, under)):
        return False
    w.delete_fact(holding, b)
    w.delete_fact(clear, under)
    w.add_fact(on, b, under)
    w.add_fact(clear, b)
    w.add_fact(handempty)
    return True


@domain.operator
def unstack(w: World, b: Block, under: Block) -> bool:
    if b == under or not (w.is_fact(on, b, under) and w.is_fact(clear, b) and w.is_fact(handempty)):
        return False
    w.delete_fact(on, b, under)
    w.delete_fact(clear, b)
    w.delete_fact(handempty)
    w.add_fact(holding, b)
    w.add_fact(clear, under)
    return True
