"""A Franka Panda whose reference folds it into itself: the hand is sent in 2 s from its start
to a point beside the base (0.05 m from the first joint's axis, 0.15 m up), where reaching it
would press the fingers into the shoulder. The default stack's self-collision constraint binds
and keeps its 10 mm between every checked capsule pair (the hand stops 6 cm short of the
point); with ``--set SelfCollision.margin`` lowered it comes closer, and the same stack
without the constraint drives the fingers 5 cm into the shoulder's capsule
(tests/test_self_collision.py)."""

from taskqp import Line, Scenario, load_robot

Q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]  # hand tcp at (0.307, 0, 0.487)


def scenario() -> Scenario:
    robot = load_robot("panda")
    return Scenario(
        name="panda_self_collision",
        robot=robot,
        q0=Q0,
        reference=Line(start=(0.307, 0.0, 0.487), goal=(0.05, 0.0, 0.15), duration=2.0),
        dt=0.001,
        duration=3.0,
    )
