; sinergy's demo: 6 objects, 6 locations, 2 briefcases; every object starts at a
; different location and must go elsewhere (generated, seed 7).
(define (problem demo)
  (:domain briefcase)
  (:objects l1 l2 l3 l4 l5 l6 - location
            b1 b2 - briefcase
            o1 o2 o3 o4 o5 o6 - obj)
  (:init
    (at b1 l1) (at b2 l4)
    (at o1 l5)
    (at o2 l1)
    (at o3 l6)
    (at o4 l4)
    (at o5 l2)
    (at o6 l3)
  )
  (:goal (and (at o1 l1) (at o2 l6) (at o3 l4) (at o4 l2) (at o5 l3) (at o6 l5))))
