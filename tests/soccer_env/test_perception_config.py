"""PerceptionConfig validation, presets and the make_perception factory."""

from __future__ import annotations

import math

import pytest

from soccer_env.perception import (
    PRESETS,
    NoisyPerception,
    PerceptionConfig,
    PerfectPerception,
    make_perception,
)
from soccer_env.perception.config import _PROBABILITIES


def test_defaults_and_presets_are_valid() -> None:
    for name in PRESETS:
        cfg = PerceptionConfig.preset(name)
        assert isinstance(cfg, PerceptionConfig)
    default = PerceptionConfig()
    assert default.step_frequency == pytest.approx(2.0)
    assert default.fov == pytest.approx(math.radians(90.0))
    assert PerceptionConfig.low().pose_noise_xy < default.pose_noise_xy
    assert PerceptionConfig.high().pose_noise_xy > default.pose_noise_xy


def test_noise_free_switches_every_term_off() -> None:
    c = PerceptionConfig.noise_free()
    assert c.fov == pytest.approx(2 * math.pi)
    zero = [
        "sway_lateral",
        "sway_heading",
        "pose_noise_xy",
        "pose_noise_theta",
        "bias_drift_xy",
        "bias_drift_theta",
        "relocalisation_rate",
        "latency_steps",
        "velocity_noise",
        "velocity_noise_omega",
        "detection_noise",
        "detection_noise_per_m",
        "velocity_noise_obstacle",
        "p_miss",
        "p_miss_ball",
        "ghost_rate",
        "p_flicker_off",
        "memory",
    ]
    for name in zero:
        assert getattr(c, name) == 0, name
    assert c.p_flicker_on == 1.0
    assert c.occlusion is False


@pytest.mark.parametrize("name", ["pose_noise_xy", "ghost_rate", "memory", "sway_heading"])
def test_negative_value_names_the_field(name: str) -> None:
    with pytest.raises(ValueError, match=rf"perception\.{name}: must be >= 0"):
        PerceptionConfig(**{name: -0.1})


@pytest.mark.parametrize("name", _PROBABILITIES)
@pytest.mark.parametrize("value", [-0.01, 1.5])
def test_probability_outside_unit_interval(name: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"perception\.{name}: must be in \[0, 1\]"):
        PerceptionConfig(**{name: value})


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"latency_steps": -1}, "latency_steps"),
        ({"latency_steps": 1.5}, "latency_steps"),
        ({"fov": 0.0}, "fov"),
        ({"fov": 7.0}, "fov"),
        ({"max_range": 0.0}, "max_range"),
        ({"bias_time_constant": 0.0}, "bias_time_constant"),
        ({"detection_noise": math.nan}, "detection_noise"),
        ({"p_miss": "0.1"}, "p_miss"),
        ({"occlusion": 1}, "occlusion"),
        ({"ball_known": 1}, "ball_known"),
        ({"ball_known": "yes"}, "ball_known"),
    ],
)
def test_other_invalid_values(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"perception\.{field}"):
        PerceptionConfig(**kwargs)


def test_from_dict_rejects_unknown_key_with_closest_name() -> None:
    with pytest.raises(ValueError, match=r"unknown field 'p_mis'.*Did you mean 'p_miss'"):
        PerceptionConfig.from_dict({"p_mis": 0.1})


def test_from_dict_with_preset_base() -> None:
    c = PerceptionConfig.from_dict({"preset": "none", "p_miss": 0.3})
    assert c.p_miss == 0.3
    assert c.pose_noise_xy == 0.0
    assert PerceptionConfig.from_dict({"ghost_rate": 1.0}).ghost_rate == 1.0


def test_ball_known_is_off_in_every_preset_and_set_through_from_dict() -> None:
    for name in PRESETS:
        assert PerceptionConfig.preset(name).ball_known is False
    assert PerceptionConfig.scaled(2.0).ball_known is False
    c = PerceptionConfig.from_dict({"preset": "default", "ball_known": True})
    assert c.ball_known is True
    assert c.fov == PerceptionConfig.default().fov  # the rest of the preset is kept
    assert PerceptionConfig.from_dict({"noise_scale": 0.5, "ball_known": True}).ball_known
    assert make_perception({"preset": "high", "ball_known": True}, dt=0.05).config.ball_known


def test_unknown_preset_lists_the_presets() -> None:
    with pytest.raises(ValueError, match=r"preset 'hihg'.*'default'.*Did you mean 'high'"):
        PerceptionConfig.preset("hihg")


def test_make_perception_accepts_every_form() -> None:
    assert isinstance(make_perception(None, dt=0.05), PerfectPerception)
    for value in ("none", "default", "low", "high", PerceptionConfig(), {"p_miss": 0.2}):
        model = make_perception(value, dt=0.05)
        assert isinstance(model, NoisyPerception)
    assert make_perception({"p_miss": 0.2}, dt=0.05).config.p_miss == 0.2
    with pytest.raises(ValueError, match=r"perception must be None, .*'default'.*got int 3"):
        make_perception(3, dt=0.05)
    with pytest.raises(ValueError, match="dt"):
        make_perception("default", dt=0.0)


def test_difficulty_knobs() -> None:
    base = PerceptionConfig()
    half = PerceptionConfig.from_dict({"noise_scale": 0.5, "flicker": 1.0})
    assert half.pose_noise_xy == pytest.approx(0.5 * base.pose_noise_xy)
    assert half.p_miss == pytest.approx(0.5 * base.p_miss)
    assert half.p_flicker_off == pytest.approx(0.1) and half.p_flicker_on == pytest.approx(0.3)
    assert half.fov == base.fov  # the view stays limited
    quiet = PerceptionConfig.scaled(0.0, flicker=0.0)
    assert quiet.sway_lateral == quiet.ghost_rate == quiet.p_flicker_off == 0.0
    with pytest.raises(ValueError, match=r"perception\.flicker: must be in \[0, 1\]"):
        PerceptionConfig.scaled(1.0, flicker=2.0)
    with pytest.raises(ValueError, match=r"perception\.noise_scale"):
        PerceptionConfig.from_dict({"noise_scale": -1.0})
    with pytest.raises(ValueError, match="either 'preset' or"):
        PerceptionConfig.from_dict({"preset": "low", "flicker": 0.5})
    with pytest.raises(ValueError, match=r"Did you mean 'noise_scale'"):
        PerceptionConfig.from_dict({"noise_scal": 0.5})
