"""
Learning weights each observation by its camera's noise covariance (no ROS).

World: the paper's airless ball (``ball_paper.yaml``) kicked by the shipped robot, seen by the
camera model of kicker_sim (:func:`~turtle_kick.model.estimation.observations.observe`) with a
range four times worse than the bearing; the learner is told that ratio, or not (ratio 1).
"""
import numpy as np
import pytest
from turtle_kick.app.learning import (
    FiredShot, LearnSettings, Measurement, ShotLearner, start_state)
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.model.map.online_correction import OnlineCorrection
from turtle_kick.model.robot.kicker import kick

CAMERA = ObservationModel(ray_ratio=4.0, duration=0.8)
SHOTS = 50


@pytest.mark.slow
def test_the_learner_weights_the_track_by_the_camera_it_is_given():
    static_map, robot = load_checked_map(ball_file='ball_paper.yaml')
    rng = np.random.default_rng(61)
    correction = OnlineCorrection(static_map.lower, static_map.upper,
                                  fingerprint=static_map.fingerprint)
    told = ShotLearner(static_map, robot.ball, correction,
                       LearnSettings(ray_ratio=CAMERA.ray_ratio, camera=CAMERA.camera))
    untold = ShotLearner(static_map, robot.ball, correction, LearnSettings(ray_ratio=1.0))
    errors = {'told': [], 'untold': []}
    for _ in range(SHOTS):
        u = (rng.uniform(0.5, 1.0), rng.uniform(-0.3, 0.5), 0.0, 0.0,
             robot.solenoid.nominal_voltage)
        flight = ball_path(kick(robot, *u).ball_state, robot.ball)
        track = observe(flight, CAMERA, rng)
        shot = FiredShot(u, 0.0)
        # The truth through the same last step: flown back from the track's first point.
        truth = start_state(flight.states_at([track.times[0]])[0], static_map.predict(u),
                            robot.ball)
        for name, learner in (('told', told), ('untold', untold)):
            measured = learner.measure(shot, track.times, track.positions)
            assert isinstance(measured, Measurement), measured.reason
            errors[name].append(np.sum((measured.measured[3:6] - truth[3:6]) ** 2))
    assert np.sum(errors['told']) < 0.85 * np.sum(errors['untold'])
