; The PDDL twin of trucks_user.py (the same problems plan in both).
(define (domain trucks-user)
  (:requirements :strips :typing)
  (:types city thing - object truck package - thing)
  (:predicates (at ?x - thing ?c - city) (in ?p - package ?t - truck) (road ?a ?b - city))
  (:action drive
    :parameters (?t - truck ?from ?to - city)
    :precondition (and (at ?t ?from) (road ?from ?to))
    :effect (and (not (at ?t ?from)) (at ?t ?to)))
  (:action load
    :parameters (?p - package ?t - truck ?c - city)
    :precondition (and (at ?p ?c) (at ?t ?c))
    :effect (and (not (at ?p ?c)) (in ?p ?t)))
  (:action unload
    :parameters (?p - package ?t - truck ?c - city)
    :precondition (and (in ?p ?t) (at ?t ?c))
    :effect (and (not (in ?p ?t)) (at ?p ?c))))
