; The PDDL twin of blocks_user.py (the same problems plan in both).
(define (domain blocks-user)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block) (ontable ?x - block) (clear ?x - block) (holding ?x - block) (handempty))
  (:action pick-up
    :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b) (handempty))
    :effect (and (not (clear ?b)) (not (ontable ?b)) (not (handempty)) (holding ?b)))
  (:action put-down
    :parameters (?b - block)
    :precondition (holding ?b)
    :effect (and (not (holding ?b)) (clear ?b) (handempty) (ontable ?b)))
  (:action stack
    :parameters (?b ?under - block)
    :precondition (and (holding ?b) (clear ?under))
    :effect (and (not (holding ?b)) (not (clear ?under)) (clear ?b) (handempty) (on ?b ?under)))
  (:action unstack
    :parameters (?b ?under - block)
    :precondition (and (on ?b ?under) (clear ?b) (handempty))
    :effect (and (not (on ?b ?under)) (not (clear ?b)) (not (handempty)) (holding ?b) (clear ?under))))
