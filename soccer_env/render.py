"""pygame rendering: pitch, robots (true pose filled, estimate outlined), humans, ball, overlays.

``rgb_array`` draws on an off-screen surface (no window); ``human`` opens a window. Controllers draw
their plans through :class:`Overlay` (``env.overlay``, or ``env.unwrapped.overlay`` for Gymnasium
envs); items stay until ``clear()`` (the env clears them on reset).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from soccer_env.config import EnvConfig
from soccer_env.state import Percept, WorldState

Color = tuple[int, int, int]

GRASS: Color = (34, 120, 50)
RUNOFF: Color = (30, 100, 44)
LINE: Color = (235, 235, 235)
TEAM: dict[str, Color] = {"blue": (40, 90, 230), "red": (220, 50, 40)}
HUMAN: Color = (240, 200, 60)
BALL: Color = (250, 250, 250)
ESTIMATE: Color = (255, 255, 255)


@dataclass
class _Item:
    kind: str  # "polyline" | "circles"
    points: np.ndarray  # (m, 2) world frame
    color: tuple[int, ...]  # tuple() of the Color passed in (pygame also takes RGBA)
    size: float  # line width in pixels, or circle radius in metres


class Overlay:
    """Drawing commands in world coordinates, drawn on top of every frame until cleared."""

    def __init__(self) -> None:
        self.items: list[_Item] = []

    def polyline(self, points: np.ndarray, color: Color = (255, 0, 255), width: int = 2) -> None:
        """A path through ``points`` ``(m, 2)`` (m), e.g. a planned path or MPC horizon."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(pts)):
            raise ValueError("overlay polyline points must be finite")
        self.items.append(_Item("polyline", pts, tuple(color), float(width)))

    def circles(
        self, centres: np.ndarray, radius: float | np.ndarray, color: Color = (255, 0, 255)
    ) -> None:
        """Outlined circles at ``centres`` ``(m, 2)`` with ``radius`` (m, scalar or ``(m,)``)."""
        pts = np.asarray(centres, dtype=float).reshape(-1, 2)
        radii = np.broadcast_to(np.asarray(radius, dtype=float), (pts.shape[0],))
        if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(radii))):
            raise ValueError("overlay circle centres and radii must be finite")
        for p, r in zip(pts, radii, strict=True):
            self.items.append(_Item("circles", p.reshape(1, 2), tuple(color), float(r)))

    def clear(self) -> None:
        self.items.clear()


# Human-mode renderers sharing the pygame display, and whether the first one initialised it (then
# the last one to close shuts it down again; a display the application opened is left alone).
_DISPLAY_USERS = 0
_DISPLAY_OWNED = False


def _acquire_display(pygame: Any) -> None:
    global _DISPLAY_USERS, _DISPLAY_OWNED
    if _DISPLAY_USERS == 0:
        _DISPLAY_OWNED = not pygame.display.get_init()
        if _DISPLAY_OWNED:
            pygame.display.init()
    _DISPLAY_USERS += 1


def _release_display(pygame: Any) -> None:
    global _DISPLAY_USERS
    _DISPLAY_USERS -= 1
    if _DISPLAY_USERS == 0 and _DISPLAY_OWNED:
        pygame.display.quit()


class Renderer:
    """Draws frames for one env; ``pixels_per_metre`` sets the resolution."""

    def __init__(
        self, config: EnvConfig, mode: str, fps: int, pixels_per_metre: float = 50.0
    ) -> None:
        import pygame

        self.pg = pygame
        self.mode = mode
        self.fps = fps
        self.field = config.field
        self.ball_radius = config.physics.ball_radius
        self.scale = pixels_per_metre
        self.half_x = config.field.length / 2 + config.field.border
        self.half_y = config.field.width / 2 + config.field.border
        self.size = (round(2 * self.half_x * self.scale), round(2 * self.half_y * self.scale))
        # rgb_array draws on an off-screen Surface: no pygame subsystem (and no video driver) is
        # needed, so nothing process-wide changes and a later "human" window still shows.
        self._open = True
        if mode == "human":
            _acquire_display(pygame)
            self.window = pygame.display.set_mode(self.size)
            pygame.display.set_caption("soccer_env")
            self.clock = pygame.time.Clock()
        self.surface = pygame.Surface(self.size)
        self.background = self._draw_pitch()

    def px(self, xy: np.ndarray) -> tuple[int, int]:
        return (
            round((xy[0] + self.half_x) * self.scale),
            round((self.half_y - xy[1]) * self.scale),
        )

    def _draw_pitch(self) -> Any:  # a pygame.Surface (pygame is imported lazily)
        pg, f = self.pg, self.field
        bg = pg.Surface(self.size)
        bg.fill(RUNOFF)
        hl, hw = f.length / 2, f.width / 2
        s = self.scale
        rect = pg.Rect(*self.px(np.array([-hl, hw])), round(f.length * s), round(f.width * s))
        bg.fill(GRASS, rect)
        pg.draw.rect(bg, LINE, rect, 2)
        pg.draw.line(bg, LINE, self.px(np.array([0, hw])), self.px(np.array([0, -hw])), 2)
        pg.draw.circle(bg, LINE, self.px(np.zeros(2)), round(f.centre_circle_radius * s), 2)
        pg.draw.circle(bg, LINE, self.px(np.zeros(2)), 3)
        for sign in (-1, 1):
            x0 = sign * hl
            pa = f.penalty_area_length
            top = self.px(np.array([min(x0, x0 - sign * pa), f.penalty_area_width / 2]))
            pg.draw.rect(bg, LINE, pg.Rect(*top, round(pa * s), round(f.penalty_area_width * s)), 2)
            gx = min(x0, x0 + sign * f.goal_depth)
            gtop = self.px(np.array([gx, f.goal_width / 2]))
            goal = pg.Rect(*gtop, round(f.goal_depth * s), round(f.goal_width * s))
            pg.draw.rect(bg, TEAM["red" if sign > 0 else "blue"], goal, 3)
        return bg

    def render(
        self, state: WorldState, percepts: list[Percept], overlay: Overlay
    ) -> np.ndarray | None:
        pg, surf, s = self.pg, self.surface, self.scale
        surf.blit(self.background, (0, 0))
        for j in range(state.n_humans):
            if state.human_active[j]:
                c = self.px(state.human_position[j])
                pg.draw.circle(surf, HUMAN, c, max(1, round(state.human_radius[j] * s)))
        for i in range(state.n_robots):
            x, y, th = state.robot_pose[i]
            r = state.robot_radius[i]
            c = self.px(state.robot_pose[i])
            pg.draw.circle(surf, TEAM[state.robot_team[i]], c, max(1, round(r * s)))
            tip = self.px(np.array([x + r * np.cos(th), y + r * np.sin(th)]))
            pg.draw.line(surf, LINE, c, tip, 3)
            if i < len(percepts):
                ex, ey, eth = percepts[i].pose
                ce = self.px(percepts[i].pose)
                pg.draw.circle(surf, ESTIMATE, ce, max(1, round(r * s)), 1)
                etip = self.px(np.array([ex + r * np.cos(eth), ey + r * np.sin(eth)]))
                pg.draw.line(surf, ESTIMATE, ce, etip, 1)
        pg.draw.circle(
            surf, BALL, self.px(state.ball_position), max(2, round(self.ball_radius * s))
        )
        for item in overlay.items:
            if item.kind == "polyline" and item.points.shape[0] >= 2:
                pts = [self.px(p) for p in item.points]
                pg.draw.lines(surf, item.color, False, pts, max(1, round(item.size)))
            elif item.kind == "circles":
                rad = max(1, round(item.size * s))
                pg.draw.circle(surf, item.color, self.px(item.points[0]), rad, 1)
        if self.mode == "human":
            self.window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.ascontiguousarray(pg.surfarray.array3d(surf).transpose(1, 0, 2))

    def close(self) -> None:
        """Release what this renderer initialised (the display, in human mode); idempotent."""
        if self._open and self.mode == "human":
            _release_display(self.pg)
        self._open = False
