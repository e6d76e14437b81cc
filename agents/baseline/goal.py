"""Where the baseline walks: the ball estimate, else the search's next view.

Two searches (``BaselineConfig.search``): ``"pattern"``, the fixed search points, only while the
ball was never seen (the old behaviour); ``"active"``, the next view that brings the most
not-yet-seen area into view per second (:mod:`agents.baseline.active_search`), also when the
last-known ball was looked at and is not there (:class:`~agents.baseline.active_search.LostBall`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.baseline.active_search import ActiveSearch, LostBall, SearchParams
from agents.baseline.ball_track import BallTrack
from agents.baseline.config import BaselineConfig
from agents.baseline.search import SearchPattern
from agents.baseline.seen_map import SeenMap
from soccer_env.config import FieldConfig
from soccer_env.perception import PerceptionConfig

# (full field of view [rad], range [m]) assumed when info["robot"] has no "camera": the
# perception's default camera.
DEFAULT_CAMERA = (PerceptionConfig().fov, PerceptionConfig().max_range)


def camera_of(robot: Any, fov_override: float | None = None) -> tuple[float, float]:
    """(full field of view [rad], range [m]) of the env's camera (``info["robot"]["camera"]``;
    the perception's default camera when the info has none); ``fov_override`` (the config's
    ``camera_fov``) replaces the field of view."""
    camera = robot.get("camera") if isinstance(robot, dict) else None
    fov, max_range = DEFAULT_CAMERA
    if isinstance(camera, dict):
        fov = float(camera.get("fov", fov))
        max_range = float(camera.get("max_range", max_range))
    if fov_override is not None:
        fov = fov_override
    return fov, max_range


class GoalChooser:
    """The search state of one controller and the choice of its goal each tick.

    :param config: the baseline's settings (``search`` and the ``search_*`` fields).
    """

    def __init__(self, config: BaselineConfig) -> None:
        self.config = config
        self.pattern = SearchPattern(config.search_points, config.search_omega)
        self._key: tuple[Any, ...] | None = None
        self.is_ball = False  # the last goal was the ball estimate (not a search view)
        self.track = BallTrack(config.ball_window, config.ball_min_speed)

    def setup(self, robot: Any, walk_speed: float, walk_turn_rate: float, omega_max: float) -> None:
        """The active search and lost-ball check for the env's camera and the robot's limits:
        cells count as looked at inside the camera's view shrunk by ``search_edge`` per side
        and ``search_range_margin``. ``walk_speed`` [m/s] and ``walk_turn_rate`` [rad/s] are
        the reference's, for the search's travel times."""
        cfg = self.config
        fov, max_range = camera_of(robot, cfg.camera_fov)
        fov = max(1e-3, fov - 2.0 * cfg.search_edge)
        pitch = FieldConfig()
        # An unlimited camera (ground-truth perception) sees the whole pitch from anywhere.
        diagonal = float(np.hypot(pitch.length, pitch.width))
        view_range = min(diagonal, max(0.1, max_range - cfg.search_range_margin))
        seen = SeenMap(
            pitch.length, pitch.width, cfg.search_cell, fov, view_range, cfg.search_looks
        )
        params = SearchParams(
            speed=walk_speed,
            walk_turn_rate=min(omega_max, walk_turn_rate),
            turn_rate=min(omega_max, cfg.search_turn_rate or omega_max),
            spacing=cfg.search_spacing,
            n_headings=cfg.search_headings,
            overhead=cfg.search_overhead,
            hysteresis=cfg.search_hysteresis,
            period=cfg.search_period,
            occlusion=cfg.search_occlusion,
            walk_gain=cfg.search_walk,
        )
        key = (fov, view_range, params)
        if self._key != key:  # the candidate views cost ~10 ms to build
            self.active = ActiveSearch(seen, params)
            self._key = key
        self.lost = LostBall(fov, view_range, cfg.search_looks)
        self.lost_guess = LostBall(fov, view_range, cfg.search_looks)

    def reset(self) -> None:
        self.pattern.reset()
        self.active.reset()
        self.lost.reset()
        self.lost_guess.reset()
        self.track.reset()
        self._guess_refuted = False  # the rolled-on ball was looked for and not there
        self._searching = False  # active: a search is under way (its map is current)
        self.is_ball = False

    def pattern_point(self, pose: np.ndarray, now: float) -> np.ndarray | None:
        """``search="pattern"`` with no ball estimate: the search point to walk to, or None to
        turn on the spot at ``search_omega``."""
        self.is_ball = False
        return self.pattern.step(pose, now)

    def choose(
        self,
        pose: np.ndarray,
        info: dict[str, Any],
        bodies: np.ndarray,
        keep_out: np.ndarray,
        now: float,
    ) -> tuple[np.ndarray | None, float, bool]:
        """Where to walk (``(xy, 0, searching)``), or a turn on the spot (``(None, omega,
        True)``): the ball estimate, else the search's next view. ``bodies`` (perceived and
        remembered) are the occluders of the seen map and the lost-ball check. With the
        pattern the ball estimate is always there (a never-seen ball is the pattern's)."""
        est = info["estimate"]
        target = info.get("target")
        self.is_ball = False
        if self.config.search == "pattern":
            self.is_ball = True
            return np.asarray(target, dtype=float)[:2], 0.0, False
        visible = bool(est.get("ball_visible", target is not None))
        if self.config.ball_predict:
            guess = self._rolled_on(target, visible, pose, bodies, now)
            if guess is not None:
                self._searching = False
                self.is_ball = True
                return guess, 0.0, False
        if target is not None and not self.lost.update(target, visible, pose, bodies):
            self._searching = False
            self.is_ball = True
            return np.asarray(target, dtype=float)[:2], 0.0, False
        if not self._searching:  # a new search (first, or the ball has moved): a fresh map
            self.active.reset()
            self._searching = True
        goal, omega = self.active.step(pose, now, bodies, keep_out)
        return goal, omega, True

    def _rolled_on(
        self,
        target: np.ndarray | None,
        visible: bool,
        pose: np.ndarray,
        bodies: np.ndarray,
        now: float,
    ) -> np.ndarray | None:
        """The place a ball seen rolling has rolled to since it left the view
        (:class:`~agents.baseline.ball_track.BallTrack`), until that place has been looked at
        (then None: the estimate and the search decide, as without the prediction)."""
        self.track.update(target, visible, now)
        if visible:
            self._guess_refuted = False
            self.lost_guess.reset()
            return None
        if self._guess_refuted:
            return None
        guess = self.track.predict(now)
        if guess is None:
            return None
        if self.lost_guess.update(guess, False, pose, bodies):
            self._guess_refuted = True
            return None
        return guess
