; a 3x3 robot-navigation problem with one block in the middle, for the tests
(define (problem rnp-3x3)
  (:domain robot-navigation)
  (:objects c0-0 c1-0 c2-0 c0-1 c1-1 c2-1 c0-2 c1-2 c2-2 - cell)
  (:init (robot-at c0-0) (clear c0-0) (north c0-0 c0-1) (east c0-0 c1-0) (clear c1-0) (north c1-0 c1-1) (east c1-0 c2-0) (west c1-0 c0-0) (clear c2-0) (north c2-0 c2-1) (west c2-0 c1-0) (clear c0-1) (north c0-1 c0-2) (south c0-1 c0-0) (east c0-1 c1-1) (block c1-1) (north c1-1 c1-2) (south c1-1 c1-0) (east c1-1 c2-1) (west c1-1 c0-1) (clear c2-1) (north c2-1 c2-2) (south c2-1 c2-0) (west c2-1 c1-1) (clear c0-2) (south c0-2 c0-1) (east c0-2 c1-2) (clear c1-2) (south c1-2 c1-1) (east c1-2 c2-2) (west c1-2 c0-2) (clear c2-2) (south c2-2 c2-1) (west c2-2 c1-2))
  (:goal (robot-at c2-2)))
