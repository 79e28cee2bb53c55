; A trap for greedy search (tests/test_bestfirst.py): going by b looks one step shorter to the
; delete relaxation, but the move on from b burns the fuel its last step needs, which the
; relaxation (deletes ignored) cannot see from b itself; going by c reaches the goal.
(define (domain fuel)
  (:requirements :strips)
  (:predicates (at-a) (at-b) (at-b2) (at-c) (mid) (fuel) (done))
  (:action a-to-b :parameters () :precondition (at-a) :effect (and (at-b) (not (at-a))))
  (:action a-to-c :parameters () :precondition (at-a) :effect (and (at-c) (not (at-a))))
  (:action b-go :parameters () :precondition (at-b) :effect (and (at-b2) (not (at-b)) (not (fuel))))
  (:action b-finish :parameters () :precondition (and (at-b2) (fuel)) :effect (done))
  (:action c-go :parameters () :precondition (at-c) :effect (and (mid) (not (at-c))))
  (:action c-finish :parameters () :precondition (mid) :effect (done)))
