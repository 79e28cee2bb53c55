"""Logistics: trucks carry packages within a city, airplanes between airports. Concepts derive
from concepts (an airport is a location); ``Object`` is any object (what ``at`` places)."""

from sinergy import Domain, Object, World

domain = Domain("logistics")


@domain.concept
class Package(Object): ...


@domain.concept
class Vehicle(Object): ...


@domain.concept
class Truck(Vehicle): ...


@domain.concept
class Airplane(Vehicle): ...


@domain.concept
class Location(Object): ...


@domain.concept
class Airport(Location): ...  # an airport is a location: trucks drive to it too


@domain.concept
class City(Object): ...


in_city = domain.predicate("in-city", Location, City, static=True)  # no operator changes it
at = domain.predicate("at", Object, Location)  # a package, a truck or an airplane
inside = domain.predicate("in", Package, Vehicle)


@domain.operator  # (load-truck p t loc): underscores become hyphens
def load_truck(w: World, p: Package, t: Truck, loc: Location) -> bool:
    if not (w.is_fact(at, t, loc) and w.is_fact(at, p, loc)):
        return False
    w.delete_fact(at, p, loc)
    w.add_fact(inside, p, t)
    return True


@domain.operator
def unload_truck(w: World, p: Package, t: Truck, loc: Location) -> bool:
    if not (w.is_fact(at, t, loc) and w.is_fact(inside, p, t)):
        return False
    w.delete_fact(inside, p, t)
    w.add_fact(at, p, loc)
    return True


@domain.operator
def load_airplane(w: World, p: Package, a: Airplane, loc: Airport) -> bool:
    if not (w.is_fact(at, a, loc) and w.is_fact(at, p, loc)):
        return False
    w.delete_fact(at, p, loc)
    w.add_fact(inside, p, a)
    return True


@domain.operator
def unload_airplane(w: World, p: Package, a: Airplane, loc: Airport) -> bool:
    if not (w.is_fact(at, a, loc) and w.is_fact(inside, p, a)):
        return False
    w.delete_fact(inside, p, a)
    w.add_fact(at, p, loc)
    return True


@domain.operator
def drive_truck(w: World, t: Truck, frm: Location, to: Location, c: City) -> bool:
    if frm == to or not (w.is_fact(at, t, frm) and w.is_fact(in_city, frm, c) and w.is_fact(in_city, to, c)):
        return False
    w.delete_fact(at, t, frm)
    w.add_fact(at, t, to)
    return True


@domain.operator
def fly_airplane(w: World, a: Airplane, frm: Airport, to: Airport) -> bool:
    if frm == to or not w.is_fact(at, a, frm):
        return False
    w.delete_fact(at, a, frm)
    w.add_fact(at, a, to)
    return True
