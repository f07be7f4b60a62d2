"""
The free ball (paper section II): flight, bounce, the hybrid automaton, geometry and aim.

:class:`Ball` (Table II) is re-exported here, so ``from turtle_kick.model.ball import Ball``.
"""
from turtle_kick.model.ball.properties import Ball

__all__ = ['Ball']
