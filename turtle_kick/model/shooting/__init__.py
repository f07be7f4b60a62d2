"""
Shooting at a goal (layer 1, beyond the paper): the goal, the opponents, and sampled paths.

Pure physics of the question "does this ball path score?", vectorised over batches of sampled
paths ``points (..., M, 3)`` at common times ``(M,)``:

* :mod:`~turtle_kick.model.shooting.goal`: the goal's plane and mouth, the first crossing of
  the plane by a sampled path and the outcome there (goal, wide, over, post).
* :mod:`~turtle_kick.model.shooting.opponents`: field players as vertical cylinders, the
  keeper's reach (reaction time, then accelerated to a top speed) and whether a path clears them.
* :mod:`~turtle_kick.model.shooting.paths`: the one adapter from the ball model's path objects
  to sampled paths (swap it for a path's own plane-crossing query when there is one).
"""
