"""``mixed``: everything together, with perception noise and flicker drawn per instance."""

from __future__ import annotations

from soccer_env.scenarios.families.layout import ROBOT_RADIUS, Layout
from soccer_env.scenarios.families.opponents import add_opponent, draw_opponent
from soccer_env.scenarios.families.people import PEOPLE, add_person, add_sudden
from soccer_env.scenarios.families.static import add_gate, add_static, place_ball


def mixed(lay: Layout) -> None:
    """The ball placed as in ``open_field``; 0-5 standing bodies (a gate in 30 % of instances),
    0-4 people of the ``crowd`` kinds, a sudden body in 40 %, 0-2 opponents of any kind and tier;
    perception ``{"noise_scale": 0.5-1.5, "flicker": 0-1}`` over the default model."""
    rng = lay.rng
    robot = lay.external_robot()
    lay.params["ball_place"] = place_ball(lay, robot)
    assert lay.ball is not None
    ball = lay.ball
    statics = int(rng.integers(0, 6))
    if statics >= 2 and rng.random() < 0.3 and _far_enough(robot, ball):
        width = 2.0 * ROBOT_RADIUS + float(rng.uniform(-0.1, 1.0))
        if add_gate(lay, robot, ball, width=width, on_line=bool(rng.random() < 0.5)):
            statics -= 2
    add_static(lay, robot, ball, statics)
    people = [str(k) for k in rng.choice(list(PEOPLE), size=int(rng.integers(0, 5)))]
    for kind in people:
        add_person(lay, kind)
    if rng.random() < 0.4:
        lay.params["sudden"] = add_sudden(lay)
    opponents = []
    for _ in range(int(rng.integers(0, 3))):
        kind, tier, side = draw_opponent(lay)
        try:
            add_opponent(lay, kind, tier, robot, ball, side=side)
        except ValueError:  # crowded: no admissible start for it
            continue
        opponents.append({"kind": kind, "tier": tier, "side": side})
    lay.params.update(statics=statics, people=people, opponents=opponents)
    lay.params["perception"] = {
        "noise_scale": round(float(rng.uniform(0.5, 1.5)), 3),
        "flicker": round(float(rng.uniform(0.0, 1.0)), 3),
    }


def _far_enough(robot: tuple[float, float, float], ball: tuple[float, float]) -> bool:
    return ((robot[0] - ball[0]) ** 2 + (robot[1] - ball[1]) ** 2) ** 0.5 >= 3.0
