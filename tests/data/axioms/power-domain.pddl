; A small power network in the style of PSR: a line is fed when a closed path of switches
; leads to it from a source (recursion), a line is dark when not fed (negation of a lower
; stratum), and a switch is safe to close when every line it touches is either fed or not
; faulty (forall over a disjunction). Written for sinergy's tests.
(define (domain power)
  (:requirements :adl :derived-predicates)
  (:types node switch)
  (:predicates (source ?n - node) (link ?s - switch ?a ?b - node) (closed ?s - switch)
               (faulty ?n - node) (repaired ?n - node)
               (fed ?n - node) (dark ?n - node) (safe ?s - switch) (all-fed))
  (:derived (fed ?n - node) (source ?n))
  (:derived (fed ?n - node)
     (exists (?s - switch ?m - node)
        (and (closed ?s) (or (link ?s ?m ?n) (link ?s ?n ?m)) (fed ?m)
             (or (not (faulty ?m)) (repaired ?m)))))
  (:derived (dark ?n - node) (not (fed ?n)))
  (:derived (safe ?s - switch)
     (forall (?n - node) (imply (exists (?m - node) (or (link ?s ?n ?m) (link ?s ?m ?n)))
                                (or (not (faulty ?n)) (repaired ?n)))))
  (:derived (all-fed) (not (exists (?n - node) (dark ?n))))
  (:action close
     :parameters (?s - switch)
     :precondition (and (not (closed ?s)) (safe ?s))
     :effect (closed ?s))
  (:action open
     :parameters (?s - switch)
     :precondition (closed ?s)
     :effect (not (closed ?s)))
  (:action repair
     :parameters (?n - node)
     :precondition (and (faulty ?n) (dark ?n))
     :effect (repaired ?n)))
