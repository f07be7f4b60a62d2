"""
Estimation from observed flights: a seen track -> the ball state and ball parameters.

:mod:`~turtle_kick.model.estimation.flight` fits the free-ball model (section II) to a track of
noisy ball positions; :mod:`~turtle_kick.model.estimation.observations` makes such tracks the way
a robot's camera sees a flight (kicker_sim uses it).
"""
from turtle_kick.model.estimation.flight import estimate_flight, EstimationError, FlightEstimate

__all__ = ['estimate_flight', 'EstimationError', 'FlightEstimate']
