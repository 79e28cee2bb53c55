(define (problem fuel-1)
  (:domain fuel)
  (:init (at-a) (fuel))
  (:goal (done)))
