; The briefcase instance of the paper's Fig. 3.
(define (problem fig3)
  (:domain briefcase)
  (:objects o1 o2 - obj
            b1 - briefcase
            l1 l2 l3 - location)
  (:init (at o1 l1) (at o2 l3) (at b1 l1))
  (:goal (and (at o1 l2))))
