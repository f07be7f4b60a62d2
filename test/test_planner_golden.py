"""
The planner's answers pinned: a speed-up of the planner must not change them.

Four plans and their refinements on the shipped map, the paper's ball and the ball in real
air, before and after a bounce, as the planner gave them before the speed work on the inner
loop (the grid start, the air path, the force law); a faster planner gives the same numbers
to 1e-12. A regression pin of the model against its earlier self (consistency), not an
accuracy test: test_planner and test_air_path_point check the answers against the world.

Pinned again once, on purpose: the one-bounce plan in air, when its apex rule became Newton on
the apex of arc 1 itself (:meth:`AirLayer.apex <turtle_kick.model.map.inversion.AirLayer.apex>`)
and the second step's Newton on the duty cycle learned to stop at its closest approach. The plan
moved by 1.8e-4 rad of lever and 8e-6 of duty: its ball arrives 0.19 cm/s off level (the new
Newton's tolerance, 5 mm of the apex's range; it was 0.001 cm/s), and it misses by 0.05 mm.
The refinement for the lever 0.01 rad off, which no duty cycle can put through the target (at
the target's range the height peaks 1.2508 mm below it), now stops at that closest approach
(1.2508 mm, by the parabola of its Newton's rejected step) instead of 1.85 mm.

Pinned again, on purpose: the straight plan in air, when the grid start in air came to correct
every grid path's error by the air's defect table (:meth:`AirLayer.start_defects
<turtle_kick.model.map.inversion.AirLayer.start_defects>`) instead of the chosen start's alone.
In air the direct route stops at the first hit near its start (the airless v_z0* is one the
air shot cannot meet), so from the new start it took another hit of the same target: 0.013 of
duty and 0.011 rad of lever lower, its v_z0 0.227 m/s off the aim's (0.217 before), 0.44 mm
from the target (3 um before; the loop's tolerance is 0.5 mm); its refinement 0.25 um.
"""
import pytest
from turtle_kick.app.planner import OK, Planner
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.robot.handling import potentiometers_from_offset

#: (ball file, target, bounces): (duty cycle, lever angle, yaw, time, predicted miss) of the
#: plan, then of its refinement for a lever settled 0.01 rad higher and a capacitor at 395 V.
PINNED = {
    ('ball_paper.yaml', (5.0, 0.2, 1.0), 0): (
        (0.8122875176617104, 0.15900043013458165, 0.03997730985905701, 0.4842587116751269,
         2.98356238954689e-05),
        (0.8385658085403678, 0.16900043013458166, 0.03998543650820885, 0.47829512970644633,
         3.609261870929359e-06)),
    ('ball_paper.yaml', (6.0, -0.2, 0.3), 1): (
        (0.7193704324136001, 0.5120002283488038, -0.03332065003079476, 0.707088206046637,
         0.00010049763708536164),
        (0.7456378463926087, 0.5220002283488038, -0.03331093871734492, 0.6939014580957612,
         9.548355200672543e-06)),
    ('ball.yaml', (5.5, 0.1, 1.2), 0): (
        (0.8923542102165736, 0.0818537335751198, 0.018169614757546526, 0.5488963123484065,
         0.0004405954930668532),
        (0.9203921545591741, 0.09185373357511979, 0.018170157484143967, 0.54219521832269,
         2.478367493452538e-07)),
    ('ball.yaml', (4.8, -0.3, 0.3), 1): (
        (0.4726661646808849, -0.03397304532560862, -0.062410084021347956, 0.8624330186177153,
         5.277598338948586e-05),
        (0.48408980311260175, -0.023973045325608615, -0.06241258965480467, 0.8492204367007906,
         0.0012507678218595109)),
}


def _numbers(plan):
    assert plan.status == OK, plan.reason
    return (plan.duty_cycle, plan.lever_angle, plan.aim_yaw, plan.time_of_arrival,
            plan.predicted_miss)


@pytest.mark.parametrize('case', list(PINNED), ids=lambda case: f'{case[0]}-k{case[2]}')
def test_plans_and_refinements_are_the_pinned_numbers(case):
    ball_file, target, bounces = case
    static_map, robot = load_checked_map(ball_file=ball_file)
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, (0.01, 0.0))
    planner.set_potentiometers(*volts, 0.0)
    planner.set_capacitor_voltage(400.0, 0.0)
    plan = planner.plan(target, bounces, 0.0)
    for stamp in (0.01, 0.035, 0.055):                   # settled over the settle time
        planner.set_lever_angle(plan.lever_angle + 0.01, stamp)
    planner.set_potentiometers(*volts, 0.055)
    planner.set_capacitor_voltage(395.0, 0.055)
    refined = planner.refine(plan, 0.055)
    for got, want in zip((_numbers(plan), _numbers(refined)), PINNED[case]):
        assert got == pytest.approx(want, rel=0, abs=1e-12)
