; from b the relaxation sees a plan (b-go, b-finish), but b-go burns the fuel b-finish needs:
; no plan, which only a search that runs out of states proves
(define (problem fuel-2)
  (:domain fuel)
  (:init (at-b) (fuel))
  (:goal (done)))
