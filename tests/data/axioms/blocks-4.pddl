(define (problem blocks-derived-4)
  (:domain blocks-derived)
  (:objects a b c d - block)
  (:init (on a b) (on b c) (ontable c) (ontable d))
  ; d above a and c above d: the tower reversed, with d in the middle
  (:goal (and (above c a) (above b c) (on d a) (not (above a d)))))
