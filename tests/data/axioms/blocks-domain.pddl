; Blocksworld whose clear, handempty and above are derived (PDDL 2.2 axioms): clear and
; handempty through negation, above recursively (the transitive closure of on).
(define (domain blocks-derived)
  (:requirements :strips :typing :negative-preconditions :equality
                 :quantified-preconditions :derived-predicates)
  (:types block)
  (:predicates (on ?x ?y - block) (ontable ?x - block) (holding ?x - block)
               (clear ?x - block) (handempty) (above ?x ?y - block))
  (:derived (clear ?x - block)
     (and (not (holding ?x)) (not (exists (?y - block) (on ?y ?x)))))
  (:derived (handempty) (forall (?x - block) (not (holding ?x))))
  (:derived (above ?x ?y - block) (on ?x ?y))
  (:derived (above ?x ?y - block) (exists (?z - block) (and (on ?x ?z) (above ?z ?y))))
  (:action pick-up
     :parameters (?x - block)
     :precondition (and (clear ?x) (ontable ?x) (handempty))
     :effect (and (not (ontable ?x)) (holding ?x)))
  (:action put-down
     :parameters (?x - block)
     :precondition (holding ?x)
     :effect (and (not (holding ?x)) (ontable ?x)))
  (:action stack
     :parameters (?x ?y - block)
     :precondition (and (holding ?x) (clear ?y) (not (= ?x ?y)))
     :effect (and (not (holding ?x)) (on ?x ?y)))
  (:action unstack
     :parameters (?x ?y - block)
     :precondition (and (on ?x ?y) (clear ?x) (handempty))
     :effect (and (holding ?x) (not (on ?x ?y)))))
