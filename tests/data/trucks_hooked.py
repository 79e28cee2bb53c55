"""trucks_user.py with the README's ``candidates=`` hook on ``drive`` (the roads from each truck's
city) and no other change: no compile hooks, no fitness of its own (the goal count). Its problems
are trucks_user.py's (``trucks-user-20.pddl``); a hook alone must not cost it the width search
``auto`` gives the plain domain (:func:`sinergy.search.registry.black_box`).

The domain is trucks_user.py's own (a fresh copy of that file's module, so the plain domain is
untouched), with ``drive`` given the hook: the one difference between the two is that line.
"""

import dataclasses
import importlib.util
from pathlib import Path

from sinergy import World

_spec = importlib.util.spec_from_file_location("_trucks_user_for_hooked", Path(__file__).with_name("trucks_user.py"))
assert _spec is not None and _spec.loader is not None
user = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(user)

domain = user.domain  # the same domain ("trucks-user"): trucks_user.py's problems load


def roads(w: World):
    """The drives that may apply: each truck from its city along each road from there."""
    for t in w.objects(user.Truck):
        frm = w.value(user.at, t)
        for to in w.values(user.road, frm):
            yield t, frm, to


domain.operators["drive"] = dataclasses.replace(domain.operators["drive"], candidates=roads)
