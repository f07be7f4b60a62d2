"""``turtle-kick shoot`` and ``turtle-kick plot shot``: the command-line contract."""
import json

import pytest


def test_shoot_json_carries_the_choice_its_inputs_and_the_alternatives(run_cli):
    out = run_cli('shoot', '--goal', 6, 0, '--keeper', 4, 0, '--obstacle', 3, 0.8, '--json',
                  check=True)
    data = json.loads(out.stdout)
    assert data['status'] == 'ok' and data['shoot'] is True
    assert data['branch'] == 'lob' and data['bounces'] in range(4) and data['chance'] > 0.9
    assert 'above the bar' in data['branches']['lob'] and 'below' in data['branches']['flat']
    assert len(data['target']) == 3 and data['target'][0] == pytest.approx(6.0)
    assert len(data['ball_state']) == 9
    assert set(data['inputs']) == {'duty_cycle', 'lever_angle', 'aim_yaw', 'ball_offset',
                                   'capacitor_voltage'}
    assert data['keeper'] == [4.0, 0.0] and data['obstacles'] == [[3.0, 0.8]]
    assert abs(data['goal']['yaw']) == pytest.approx(3.14159, abs=1e-4)   # facing the robot
    alternatives = data['alternatives']
    assert alternatives and all({'target', 'bounces', 'branch', 'chance'} <= set(a)
                                for a in alternatives)
    assert all(a['chance'] <= data['chance'] for a in alternatives)


def test_shoot_text_and_a_rejection_is_an_answer(run_cli):
    out = run_cli('shoot', '--goal', 6, 0, '--keeper', 5.9, 0, '--min-chance', 0.99, check=True)
    assert out.stdout.startswith('rejected: the best chance') and 'alternative' in out.stdout


@pytest.mark.parametrize('args, words', [
    (['shoot', '--goal', '-6', '0'], 'goal behind the robot'),
    (['shoot', '--goal', '6', 'nan'], 'not a finite number'),
    (['shoot', '--goal', '6', '0', '--goal-yaw', '0'], 'faces away'),
    (['shoot', '--goal', '6', '0', '--keeper', 'inf', '0'], 'not a finite number'),
    (['shoot', '--goal', '6', '0', '--samples', '1'], '--samples'),
    (['shoot', '--goal', '6', '0', '--capacitor-voltage', '100'], 'outside the map'),
    (['shoot', '--goal', '6', '0', '--keeper-config', 'ball.yaml'], "no section 'keeper'"),
    (['plot', 'shot', '--goal', '6', '0', '--output', 'shot.jpg'], '.png'),
])
def test_bad_input_exits_2_with_one_line(run_cli, args, words):
    out = run_cli(*args)
    assert out.returncode == 2, out.stdout
    assert len(out.stderr.strip().splitlines()) == 1 and words in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr


def test_plot_shot_writes_the_goal_seen_from_the_ball(run_cli, tmp_path):
    out = run_cli('plot', 'shot', '--goal', 5, 0.5, '--keeper', 4.9, 0.5, '--output',
                  tmp_path / 'shot.png', '--json', check=True)
    data = json.loads(out.stdout)
    assert (data['width'], data['height']) == (800, 500)
    assert (tmp_path / 'shot.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
