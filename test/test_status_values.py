"""kick/status values: plain text with flat keys, read back by messages.status_values."""
import numpy as np
from turtle_kick.nodes import messages

VALUES = {'phase': 'fired', 'target': (6.5, 0.0, 1.51), 'ball_state': np.arange(9) / 4,
          'bounces': 0, 'predicted_miss': 0.0123456789, 'on_bound': None,
          'correction': {'shots': 3, 'active': True, 'applied': ['vx', 'vz'], 'reason': '',
                         'estimates': {'vx': {'bias': 0.01, 'duty_cycle': -0.2}}}}


def test_every_value_is_one_plain_line_under_a_flat_key():
    status = messages.status('/kick_planner', 'ok', 'fired', VALUES)
    text = {item.key: item.value for item in status.values}
    assert text == {
        'phase': 'fired', 'target': '6.5, 0, 1.51',
        'ball_state': '0, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 1.75, 2', 'bounces': '0',
        'predicted_miss': '0.0123457', 'correction.shots': '3', 'correction.active': 'true',
        'correction.applied': 'vx, vz', 'correction.reason': '',
        'correction.estimates.vx.bias': '0.01', 'correction.estimates.vx.duty_cycle': '-0.2'}


def test_status_values_reads_them_back_grouped_by_their_dotted_keys():
    values = messages.status_values(messages.status('/kick_planner', 'ok', 'fired', VALUES))
    assert values['target'] == '6.5, 0, 1.51' and values['phase'] == 'fired'
    assert [float(v) for v in values['ball_state'].split(', ')] == list(np.arange(9) / 4)
    assert values['correction']['shots'] == '3'
    assert values['correction']['estimates'] == {'vx': {'bias': '0.01', 'duty_cycle': '-0.2'}}
    assert 'on_bound' not in values
