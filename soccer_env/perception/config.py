"""Perception noise configuration: one frozen dataclass, validated, with named presets.

Every term can be set to zero; :meth:`PerceptionConfig.noise_free` does so for all of them, which
makes :class:`~soccer_env.perception.model.NoisyPerception` return ground truth (full view).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Integral, Real
from typing import Any

from soccer_env.validation import closest_hint

# Fields that are probabilities (checked against [0, 1]); every other numeric field must be >= 0.
_PROBABILITIES = ("p_miss", "p_miss_ball", "p_flicker_off", "p_flicker_on")
_FLAGS = ("occlusion", "ball_known")  # bool fields
# Bounds on the knobs whose memory grows with their value, far beyond any plausible setting
# (docs/performance.md has the sizes).
MAX_LATENCY_STEPS = 100  # past pose estimates kept per robot: 5 s at 20 Hz
MAX_GHOST_RATE = 100.0  # 1/s per robot: 250x the default, inside the pre-drawn Poisson table


@dataclass(frozen=True)
class PerceptionConfig:
    """Noise model of one adult-size humanoid's localisation and vision.

    Defaults are plausible for an adult-size humanoid walking at ~2 steps/s with a head camera
    (the paper names bipedal sway, a limited FOV and flickering detections as the hard parts; it
    gives no figures, so these are engineering guesses, documented per field).

    Pose estimate (what the robot believes about itself): ``truth + sway + bias + white``, delayed
    by ``latency_steps`` control steps. The bias is an Ornstein-Uhlenbeck process; relocalisation
    jumps are Poisson events that add a Gaussian step to the bias (so they decay with it).

    ``ball_known`` (default False) is an evaluation option, not noise: the ball is reported as a
    shared team ball model would give it (see the field's comment).
    """

    # --- pose estimate ---
    step_frequency: float = 2.0  # Hz, gait step frequency driving the sway
    sway_lateral: float = 0.03  # m, amplitude of the lateral (body-y) sway
    sway_heading: float = 0.04  # rad, amplitude of the heading (yaw) sway (~2.3 deg)
    pose_noise_xy: float = 0.01  # m, white-noise std per axis
    pose_noise_theta: float = 0.01  # rad, white-noise std
    bias_drift_xy: float = 0.01  # m/sqrt(s), OU diffusion of the position bias
    bias_drift_theta: float = 0.005  # rad/sqrt(s), OU diffusion of the heading bias
    bias_time_constant: float = 10.0  # s, OU mean-reversion time (> 0)
    relocalisation_rate: float = 0.05  # 1/s, Poisson rate of relocalisation jumps
    relocalisation_jump_xy: float = 0.25  # m, std of a jump per axis
    relocalisation_jump_theta: float = 0.08  # rad, std of a jump
    latency_steps: int = 1  # control steps: the estimate is this many steps old
    velocity_noise: float = 0.05  # m/s, white-noise std on the (delayed) true velocity
    velocity_noise_omega: float = 0.05  # rad/s, white-noise std on the yaw rate
    # --- detections ---
    fov: float = math.radians(90.0)  # rad, full horizontal camera field of view (<= 2 pi)
    max_range: float = 7.0  # m, detection range limit
    occlusion: bool = True  # bodies hidden in the angular shadow of nearer bodies
    detection_noise: float = 0.03  # m, position-noise std at zero range (per axis)
    detection_noise_per_m: float = 0.02  # m/m, extra std per metre of range
    velocity_noise_obstacle: float = 0.15  # m/s, std on detected obstacles' velocity
    p_miss: float = 0.05  # probability a visible body is missed in one step
    p_miss_ball: float = 0.1  # probability a visible ball is missed in one step
    ghost_rate: float = 0.4  # 1/s, Poisson rate of false positives per robot (placed in FOV)
    ghost_radius: float = 0.3  # m, radius reported for a ghost
    p_flicker_off: float = 0.03  # per step, on -> off probability of a body's flicker chain
    p_flicker_on: float = 0.3  # per step, off -> on probability
    memory: float = 0.5  # s, a body unseen for up to this long is still reported (last position)
    memory_inflation: float = 0.3  # m/s, remembered radius grows by this per second of age
    # --- evaluation option ---
    # A shared team ball model: every robot is given the ball every step as visible (age 0) at
    # its true world position plus Gaussian noise of std ``detection_noise`` per axis (the
    # zero-range detection noise, from a stream of its own), whatever the FOV, range, occlusion
    # and misses; obstacles and the pose estimate are unaffected. Compares navigation without
    # search. Off in every preset.
    ball_known: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _FLAGS:
                if not isinstance(value, bool):
                    raise ValueError(f"perception.{f.name}: expected a bool, got {value!r}")
                continue
            if f.name == "latency_steps":
                if isinstance(value, bool) or not isinstance(value, Integral) or value < 0:
                    raise ValueError(
                        f"perception.latency_steps: expected an integer >= 0, got {value!r}"
                    )
                if int(value) > MAX_LATENCY_STEPS:  # int() is exact for an Integral
                    raise ValueError(
                        f"perception.latency_steps: must be in [0, {MAX_LATENCY_STEPS}] control "
                        f"steps (the past estimates are kept in memory), got {value!r}"
                    )
                object.__setattr__(self, "latency_steps", int(value))  # numpy ints -> int
                continue
            if isinstance(value, bool) or not isinstance(value, Real):
                raise ValueError(f"perception.{f.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"perception.{f.name}: must be finite, got {value!r}")
            if f.name in _PROBABILITIES:
                # == `not 0.0 <= value <= 1.0` for a finite value; numbers.Real declares only
                # __lt__/__le__, so the chained form does not type-check.
                if value < 0.0 or not value <= 1.0:
                    raise ValueError(f"perception.{f.name}: must be in [0, 1], got {value!r}")
            elif value < 0.0:
                raise ValueError(f"perception.{f.name}: must be >= 0, got {value!r}")
        if self.bias_time_constant <= 0.0:
            raise ValueError(
                f"perception.bias_time_constant: must be > 0 s, got {self.bias_time_constant!r}"
            )
        if not 0.0 < self.fov <= 2.0 * math.pi:
            raise ValueError(f"perception.fov: must be in (0, 2*pi] rad, got {self.fov!r}")
        if self.max_range <= 0.0:
            raise ValueError(f"perception.max_range: must be > 0 m, got {self.max_range!r}")
        if self.ghost_rate > MAX_GHOST_RATE:
            raise ValueError(
                f"perception.ghost_rate: must be in [0, {MAX_GHOST_RATE:g}] per second and robot "
                f"(ghosts are pre-drawn in memory), got {self.ghost_rate!r}"
            )

    # --- presets ---
    @classmethod
    def noise_free(cls) -> PerceptionConfig:
        """Everything off: estimates equal ground truth, full 360 deg view, unlimited range."""
        return cls(
            sway_lateral=0.0,
            sway_heading=0.0,
            pose_noise_xy=0.0,
            pose_noise_theta=0.0,
            bias_drift_xy=0.0,
            bias_drift_theta=0.0,
            relocalisation_rate=0.0,
            relocalisation_jump_xy=0.0,
            relocalisation_jump_theta=0.0,
            latency_steps=0,
            velocity_noise=0.0,
            velocity_noise_omega=0.0,
            fov=2.0 * math.pi,
            max_range=1e6,
            occlusion=False,
            detection_noise=0.0,
            detection_noise_per_m=0.0,
            velocity_noise_obstacle=0.0,
            p_miss=0.0,
            p_miss_ball=0.0,
            ghost_rate=0.0,
            p_flicker_off=0.0,
            p_flicker_on=1.0,
            memory=0.0,
            memory_inflation=0.0,
        )

    @classmethod
    def default(cls) -> PerceptionConfig:
        """The realistic adult-size humanoid setting (the dataclass defaults)."""
        return cls()

    @classmethod
    def low(cls) -> PerceptionConfig:
        """Half the noise of :meth:`default`, a wider FOV, rarer flicker and ghosts."""
        return _scaled(cls(), 0.5, fov=math.radians(120.0))

    @classmethod
    def high(cls) -> PerceptionConfig:
        """Roughly double the noise of :meth:`default`: a bad day at the competition."""
        return _scaled(cls(), 2.0, fov=math.radians(70.0), max_range=5.0)

    @classmethod
    def preset(cls, name: str) -> PerceptionConfig:
        """A preset by name: one of :data:`PRESETS`."""
        if name not in PRESETS:
            hint = closest_hint(name, PRESETS)
            raise ValueError(f"perception preset {name!r}: expected one of {list(PRESETS)}.{hint}")
        return getattr(cls, PRESETS[name])()

    @classmethod
    def scaled(cls, noise_scale: float = 1.0, flicker: float | None = None) -> PerceptionConfig:
        """Difficulty knobs over :meth:`default` (the random scenario generator uses them).

        :param noise_scale: >= 0, multiplies every noise amplitude, std, rate and miss
            probability of the default (0: noise-free estimates, but the FOV, range, occlusion
            and memory of the default remain).
        :param flicker: in [0, 1]: ``p_flicker_off = 0.1 * flicker`` per step with
            ``p_flicker_on = 0.3`` (0: no flicker); ``None`` keeps the scaled default.
        """
        if not (_is_number(noise_scale) and noise_scale >= 0.0):
            raise ValueError(
                f"perception.noise_scale: must be a finite number >= 0, got {noise_scale!r}"
            )
        config = _scaled(cls(), float(noise_scale))
        if flicker is not None:
            if not (_is_number(flicker) and 0.0 <= flicker <= 1.0):
                raise ValueError(f"perception.flicker: must be in [0, 1], got {flicker!r}")
            config = replace(config, p_flicker_off=0.1 * flicker, p_flicker_on=0.3)
        return config

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PerceptionConfig:
        """Build from a dict (e.g. a TOML table). The base is ``preset`` (a name), or the
        :meth:`scaled` knobs ``noise_scale`` / ``flicker``, or the default; the other keys are
        fields that override it. Unknown keys are rejected with the closest valid name."""
        data = dict(data)
        names = [f.name for f in fields(cls)]
        for key in data:
            if key not in names and key not in _KNOBS:
                hint = closest_hint(key, [*names, *_KNOBS])
                raise ValueError(f"perception: unknown field {key!r}.{hint}")
        if "preset" in data:
            if "noise_scale" in data or "flicker" in data:
                raise ValueError("perception: give either 'preset' or 'noise_scale'/'flicker'")
            base = cls.preset(data.pop("preset"))
        elif "noise_scale" in data or "flicker" in data:
            base = cls.scaled(data.pop("noise_scale", 1.0), data.pop("flicker", None))
        else:
            base = cls()
        return replace(base, **data)


_KNOBS = ("preset", "noise_scale", "flicker")


def _is_number(x: object) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool) and math.isfinite(x)


# Preset name -> classmethod name.
PRESETS: dict[str, str] = {
    "none": "noise_free",
    "noise_free": "noise_free",
    "low": "low",
    "default": "default",
    "high": "high",
}

# Scaled by the low/high presets (amplitudes, stds, rates and miss/flicker probabilities).
_SCALED = (
    "sway_lateral",
    "sway_heading",
    "pose_noise_xy",
    "pose_noise_theta",
    "bias_drift_xy",
    "bias_drift_theta",
    "relocalisation_rate",
    "relocalisation_jump_xy",
    "relocalisation_jump_theta",
    "velocity_noise",
    "velocity_noise_omega",
    "detection_noise",
    "detection_noise_per_m",
    "velocity_noise_obstacle",
    "p_miss",
    "p_miss_ball",
    "ghost_rate",
    "p_flicker_off",
)


def _scaled(base: PerceptionConfig, factor: float, **overrides: Any) -> PerceptionConfig:
    values = {name: getattr(base, name) * factor for name in _SCALED}
    for name in _PROBABILITIES:
        if name in values:
            values[name] = min(values[name], 1.0)
    values.update(overrides)
    return replace(base, **values)
