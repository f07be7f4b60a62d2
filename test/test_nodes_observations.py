"""
kicker_sim's camera over real DDS: kick/ball_observations at the set rate, noise and latency.

World: kicker_sim runs the example truth robot (robot_truth_example.yaml); its true initial
state (kick/ball_velocity) is the reference the observations and the estimate are checked on.
"""
import numpy as np
import pytest
from ros_harness import RosTestNode, start, stop_all
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation import estimate_flight
from turtle_kick.nodes import messages, topics

RATE, NOISE, LATENCY, DURATION = 100.0, 0.01, 0.05, 0.8
CAMERA = {'robot_file': 'robot_truth_example.yaml', 'ball_file': 'ball.yaml',
          'observation_rate': RATE,
          'observation_noise': NOISE, 'observation_latency': LATENCY,
          'observation_duration': DURATION, 'seed': 4, 'recharge_time_constant': 0.1}
SIMS = {'/cam_a': CAMERA, '/cam_off': {**CAMERA, 'observation_rate': 0.0}}
TRUTH_BALL = load_robot('robot_truth_example.yaml', 'ball.yaml').ball      # air on turf


def nanoseconds(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.fixture(scope='module')
def shot():
    ros = RosTestNode('observation_test')
    arrivals = []
    for namespace in SIMS:
        ros.record(namespace, topics.BALL_VELOCITY, topics.BALL_PATH, topics.BALL_OBSERVATIONS,
                   topics.LEVER_ANGLE)
    topics.subscription(ros.node, topics.BALL_OBSERVATIONS, lambda m: arrivals.append(
        (ros.node.get_clock().now().nanoseconds, nanoseconds(m.header.stamp))), '/cam_a')
    processes = {ns: start('kicker_sim', ns, **params) for ns, params in SIMS.items()}
    try:
        for namespace, process in processes.items():
            process.wait_ready()
            ros.wait_for_subscribers(namespace, topics.DUTY_CYCLE_CMD)
            process.wait_commanded(commands=(topics.DUTY_CYCLE_CMD,))   # it hears this node
            for name in (topics.BALL_OBSERVATIONS, topics.BALL_VELOCITY, topics.BALL_PATH):
                ros.wait_for_publishers(namespace, name)      # matched: none of them is lost
            # A match seen from this side does not say the sim's writers know this node's
            # readers yet (a shot published before that is lost): one of its messages has.
            ros.wait_for(namespace, topics.LEVER_ANGLE)
            ros.publish(namespace, topics.DUTY_CYCLE_CMD, messages.float64(0.7))
        frames = int(RATE * DURATION) - 1
        observations = ros.wait_for('/cam_a', topics.BALL_OBSERVATIONS, count=frames)
        velocity = ros.wait_for('/cam_a', topics.BALL_VELOCITY)[0]
        path = ros.wait_for('/cam_a', topics.BALL_PATH)[0]
        ros.wait_for('/cam_off', topics.BALL_VELOCITY)
        yield ros, velocity, observations, arrivals, path
    finally:
        ros.close()
        codes = stop_all(processes.values())
    assert set(codes.values()) == {0}, codes


def track_of(velocity, observations):
    kicked = nanoseconds(velocity.header.stamp)
    times = np.array([(nanoseconds(m.header.stamp) - kicked) * 1e-9 for m in observations])
    positions = np.array([messages.point_xyz(m.point) for m in observations])
    return times, positions


def true_state(velocity, path) -> np.ndarray:
    """Return the true q0: the path's first pose (t = 0) and the kick's velocity and spin."""
    linear, angular = velocity.twist.linear, velocity.twist.angular
    return np.array([*messages.point_xyz(path.poses[0].pose.position), linear.x, linear.y,
                     linear.z, angular.x, angular.y, angular.z])


def test_observations_come_at_the_rate_stamped_with_their_capture_time(shot):
    _, velocity, observations, _, _ = shot
    times, _ = track_of(velocity, observations)
    assert all(m.header.frame_id == 'base_link' for m in observations)
    assert 0.0 <= times[0] < 1 / RATE and times[-1] < DURATION
    assert np.allclose(np.diff(times), 1 / RATE, atol=2e-9)


def test_observations_have_the_set_noise_around_the_true_flight(shot):
    _, velocity, observations, _, path = shot
    times, positions = track_of(velocity, observations)
    truth = ball_path(true_state(velocity, path), TRUTH_BALL).states_at(times)[:, 0:3]
    rms = np.sqrt(np.mean((positions - truth) ** 2))
    assert rms == pytest.approx(NOISE, rel=0.2)


def test_observations_arrive_after_the_latency(shot):
    _, _, observations, arrivals, _ = shot
    delays = np.array([(arrived - stamp) * 1e-9 for arrived, stamp in arrivals])
    assert delays.size >= len(observations) - 1
    assert np.all(delays >= LATENCY - 1e-3)
    assert np.median(delays) < LATENCY + 0.1


def test_the_truth_robot_pushes_the_ball_sideways_and_the_estimate_finds_its_state(shot):
    _, velocity, observations, _, path = shot
    assert velocity.twist.linear.y == pytest.approx(0.06, abs=1e-9)   # handler side push
    times, positions = track_of(velocity, observations)
    estimate = estimate_flight(times, positions, TRUTH_BALL, noise=NOISE)
    truth = ball_path(true_state(velocity, path), TRUTH_BALL).states_at([estimate.time])[0]
    error = estimate.state - truth
    assert estimate.outliers == () and estimate.time == times[0]
    assert np.linalg.norm(error[3:6]) < 0.01 * np.linalg.norm(truth[3:6])
    assert np.all(np.abs(error[0:6]) < 4 * estimate.standard_deviation[0:6])


def test_a_camera_at_rate_0_publishes_nothing(shot):
    ros = shot[0]
    assert ros.count('/cam_off', topics.BALL_OBSERVATIONS) == 0
