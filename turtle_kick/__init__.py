"""
turtle_kick: kick a ball to a 3-D target, through the air and after bounces.

Implements Senden, Douven and van de Molengraft, "A Model-Based Approach to Reach a 3D Target
with a Soccer Ball, Kicked by a Soccer Robot" (Tech United Eindhoven). Physics lives in
:mod:`turtle_kick.model` (numpy/scipy only); ROS 2 nodes in :mod:`turtle_kick.nodes`.
"""

__version__ = '0.1.0'
