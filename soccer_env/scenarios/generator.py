"""Random scenarios with difficulty knobs: how many obstacles, how fast, how noisy, how flickery."""

from __future__ import annotations

import numpy as np

from soccer_env.scenarios.spec import HumanSpec, RobotSpec, Scenario, red_opponent

TIERS = ("easy", "medium", "hard")


def random_scenario(
    rng: np.random.Generator | int,
    *,
    count: int = 4,
    speed: float = 0.5,
    noise: float = 0.0,
    flicker: float = 0.0,
    opponent_share: float = 0.5,
    time_limit: float = 30.0,
) -> Scenario:
    """A go-to-ball scenario for ``blue_0`` among ``count`` moving obstacles.

    :param count: obstacles (opponent robots and walking referees), in [0, 12].
    :param speed: in [0, 1]: opponents' speed fraction and referees' walking speed (x 1.5 m/s);
        opponents' tier follows it (< 0.34 easy, < 0.67 medium, else hard).
    :param noise: in [0, 1]: scale of the bipedal pose and detection noise (0: ground truth).
    :param flicker: in [0, 1]: rate of the detection on/off process (0: none).
    :param opponent_share: in [0, 1]: fraction of the obstacles that are opponent robots.
    """
    if not isinstance(count, (int, np.integer)) or not 0 <= count <= 12:
        raise ValueError(f"count must be an int in [0, 12], got {count!r}")
    for name, value in (
        ("speed", speed),
        ("noise", noise),
        ("flicker", flicker),
        ("opponent_share", opponent_share),
    ):
        if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
            raise ValueError(f"{name} must be in [0, 1], got {value!r}")
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"time_limit must be > 0 s, got {time_limit!r}")
    rng = np.random.default_rng(rng)
    tier = TIERS[min(2, int(speed * 3))]
    n_opp = round(count * opponent_share)
    robots = [RobotSpec(team="blue", region=(-6.0, -3.0, -3.0, 3.0), heading=0.0)]
    behaviours = ("ball_chaser", "interceptor")
    for _ in range(n_opp):
        b = behaviours[int(rng.integers(len(behaviours)))]
        robots.append(red_opponent(b, tier, speed_fraction=float(max(0.1, speed))))
    humans = []
    for _ in range(count - n_opp):
        pts = rng.uniform((-4.0, -4.0), (4.0, 4.0), size=(3, 2)).round(2).tolist()
        humans.append(
            HumanSpec(
                position=tuple(pts[0]),
                radius=float(rng.uniform(0.25, 0.5)),
                behaviour="referee" if speed > 0 else "standing",
                params={"waypoints": pts, "speed": 1.5 * speed} if speed > 0 else {},
            )
        )
    perception = None
    if noise > 0 or flicker > 0:
        # Consumed by soccer_env.perception.make_perception (the perception layer's config).
        perception = {"noise_scale": float(noise), "flicker": float(flicker)}
    return Scenario(
        name=f"random_c{count}_s{speed:g}_n{noise:g}_f{flicker:g}",
        robots=tuple(robots),
        humans=tuple(humans),
        ball_region=(0.0, 5.0, -3.0, 3.0),
        perception=perception,
        time_limit=float(time_limit),
        description="random go-to-ball scenario",
    )
