"""The game on the simulated field: goals counted and the ball put back, the opponents
playing the ball, the robots touching it."""

import math

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.match import Match
from mi20.sim.physics import SimField, Team

FIELD = Field.named("5x5")


def play_until(sim, match, seconds, step=1 / 30):
    scored = []
    for _ in range(round(seconds / step)):
        match.step(sim.robots())
        sim.advance(step)
        scored.append(match.referee(sim.robots()))
    return scored


def test_a_ball_kicked_into_a_goal_counts_and_goes_back_to_the_centre_spot_at_rest():
    sim = SimField(FIELD, {1: Pose(-0.5, 0.5, 0.0)}, {1: Pose(0.5, -0.5, 0.0)},
                   ball=(0.8, 0.05))
    match = Match(sim)
    sim.kick_ball(1.5, 0.0)  # into the goal at +x, the opponents': own scores
    scored = [s for s in play_until(sim, match, 0.5) if s is not None]
    assert scored == ["own"] and (match.score.own, match.score.opponents) == (1, 0)
    # in the referee's hand for a second: off the field, the opponents standing
    assert not match.in_play and sim.ball().y > FIELD.width / 2 + 0.5
    opponent = next(r for r in sim.robots() if r.team is Team.OPPONENT)
    assert math.hypot(opponent.velocity.vx, opponent.velocity.vy) < 0.01
    assert set(play_until(sim, match, 1.0)) == {None}
    ball = sim.ball()
    assert match.in_play and (ball.x, ball.y, ball.vx, ball.vy) == (0.0, 0.0, 0.0, 0.0)
    sim.place_ball(-0.8, 0.0)
    sim.kick_ball(-2.0, 0.0)  # and the other way: the opponents score
    assert [s for s in play_until(sim, match, 0.5) if s is not None] == ["opponent"]
    assert str(match.score) == "1:1"


def test_without_a_pause_the_ball_is_back_on_the_centre_spot_at_once():
    sim = SimField(FIELD, {1: Pose(-0.5, 0.5, 0.0)}, ball=(0.8, 0.05))
    match = Match(sim, pause=0.0)
    sim.kick_ball(1.5, 0.0)
    assert [s for s in play_until(sim, match, 0.5) if s is not None] == ["own"]
    ball = sim.ball()
    assert match.in_play and (ball.x, ball.y, ball.vx, ball.vy) == (0.0, 0.0, 0.0, 0.0)


def test_a_ball_against_the_goal_post_is_no_goal():
    sim = SimField(FIELD, {1: Pose(-0.5, 0.5, 0.0)}, ball=(0.8, 0.5))
    match = Match(sim)
    sim.kick_ball(1.5, 0.0)  # at the end wall beside the goal
    assert set(play_until(sim, match, 1.0)) == {None}


def test_the_kick_off_spot_is_the_centre_unless_a_robot_stands_on_it():
    sim = SimField(FIELD, {1: Pose(0.0, 0.0, 0.0)}, ball=(0.5, 0.0))
    match = Match(sim)
    # the ball clear of the robot: more than its half diagonal (0.053 m) + the ball's radius
    # (0.021 m) + 0.01 m from its centre; 0.1 m up is the first such point on the line
    assert match.kick_off_spot(sim.robots()) == (0.0, 0.1)
    sim.place(Team.OWN, 1, Pose(0.5, 0.5, 0.0))
    assert match.kick_off_spot(sim.robots()) == (0.0, 0.0)


def test_the_opponents_go_for_the_ball_and_push_it_at_our_goal():
    own = {1: Pose(-1.0, 0.8, 0.0)}
    opponents = {1: Pose(0.6, 0.3, math.pi), 2: Pose(0.9, -0.6, math.pi)}
    sim = SimField(FIELD, own, opponents, ball=(0.0, 0.0))
    match = Match(sim)
    touched = False
    for _ in range(90):  # 3 s
        match.step(sim.robots())
        sim.advance(1 / 30)
        touched |= (Team.OPPONENT, 1) in sim.ball_touches()
    ball = sim.ball()
    assert touched and ball.x < -0.2  # pushed towards the goal at -x
    assert sim.ball_touches() <= {(Team.OPPONENT, 1), (Team.OPPONENT, 2), (Team.OWN, 1)}
    own_robot = next(r for r in sim.robots() if r.team is Team.OWN)
    assert (own_robot.pose.x, own_robot.pose.y) == (-1.0, 0.8)  # ours are not the match's


def test_without_a_ball_the_opponents_stand_still_and_nothing_is_scored():
    sim = SimField(FIELD, {1: Pose(-0.5, 0.0, 0.0)}, {1: Pose(0.5, 0.0, math.pi)})
    match = Match(sim)
    assert set(play_until(sim, match, 0.5)) == {None}
    opponent = next(r for r in sim.robots() if r.team is Team.OPPONENT)
    assert opponent.pose == Pose(0.5, 0.0, math.pi) and sim.ball_touches() == set()
