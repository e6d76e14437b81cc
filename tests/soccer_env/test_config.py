"""Configuration: validation names the field and range; unknown keys get the closest name."""

from __future__ import annotations

import pytest

import soccer_env
from soccer_env.config import (
    EnvConfig,
    PhysicsConfig,
    RobotConfig,
    TaskConfig,
    load_config_toml,
    make_config,
)


@pytest.mark.parametrize(
    ("cls", "kwargs", "needle"),
    [
        (RobotConfig, {"radius": -0.1}, "robot.radius must be in [0.05, 2.0]"),
        (RobotConfig, {"vx_min": 0.5}, "robot.vx_min must be in [-20.0, 0.0]"),
        (RobotConfig, {"ax_max": 0.0}, "robot.ax_max must be in (0.0, 100.0]"),
        (PhysicsConfig, {"control_hz": 30.0}, "integer multiple"),
        (PhysicsConfig, {"ball_rolling_decel": float("nan")}, "physics.ball_rolling_decel"),
        (TaskConfig, {"kind": "tennis"}, "task.kind must be one of ['gotoball', 'match']"),
        (TaskConfig, {"time_limit": 0.0}, "task.time_limit must be in (0.0"),
    ],
)
def test_invalid_values_name_field_and_range(cls, kwargs, needle):
    with pytest.raises(ValueError, match=None) as err:
        cls(**kwargs)
    assert needle in str(err.value)


def test_unknown_kwarg_suggests_closest_name():
    with pytest.raises(ValueError, match="Did you mean 'scenario'"):
        soccer_env.parallel_env(info_mode="full", scenarioo="paper_fig10")
    with pytest.raises(ValueError, match="Did you mean 'vx_max'"):
        make_config(robot={"vxmax": 1.0})


def test_section_dicts_override_only_given_keys():
    cfg = make_config(robot={"vx_max": 1.5}, task="match")
    assert cfg.robot.vx_max == 1.5
    assert cfg.robot.vy_max == RobotConfig().vy_max
    assert cfg.task.kind == "match"
    assert isinstance(EnvConfig(robot={"radius": 0.4}).robot, RobotConfig)


def test_env_uses_config_limits():
    env = soccer_env.parallel_env(info_mode="full", robot={"vx_max": 1.0})
    _, infos = env.reset(seed=0)
    assert infos["blue_0"]["robot"]["limits"]["vx_max"] == 1.0


def test_toml_loading_rejects_typos(tmp_path):
    good = tmp_path / "good.toml"
    good.write_text("[robot]\nradius = 0.35\n[physics]\ncontrol_hz = 10.0\n")
    cfg = load_config_toml(good)
    assert cfg.robot.radius == 0.35 and cfg.physics.substeps == 10
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nradiuss = 0.35\n")
    with pytest.raises(ValueError, match="Did you mean 'radius'"):
        load_config_toml(bad)
