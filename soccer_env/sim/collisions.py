"""Collision counting from pymunk contact callbacks: robot vs robot, human or wall, not the ball.

Robots are velocity-driven, so two bodies pressed together can lose and regain contact within a
few substeps; one physical collision must count once. A pair's contact-begin therefore counts only
when the pair has been apart for more than :data:`COLLISION_DEBOUNCE` seconds (or never touched).
The four wall segments are one body: a robot pushed into a corner touches two segments but
collides once.
Callbacks are bound methods (never lambdas) so the owner stays picklable.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pymunk

ROBOT, HUMAN, WALL, BALL = 1, 2, 3, 4  # pymunk collision types
COLLISION_TYPES = ("robot", "human", "wall")  # columns of ContactCounter.counts
COLLISION_DEBOUNCE = 0.25  # s a pair must be apart before a new contact counts again

Key = tuple[int, int]  # (collision type, index)


class ContactCounter:
    """Counts contact-begins per robot and kind of body hit.

    :param shape_index: shape -> index of its robot or human in the world.
    """

    def __init__(self, n_robots: int, shape_index: dict[pymunk.Shape, int]) -> None:
        self.counts = np.zeros((n_robots, len(COLLISION_TYPES)), dtype=np.int64)
        self.shape_index = shape_index
        self.separated_at: dict[tuple[Key, Key], float] = {}
        self.touching: dict[tuple[Key, Key], int] = {}  # open contacts per pair (wall segments)
        self.time = 0.0  # s, advanced by the world every substep

    def attach(self, space: pymunk.Space) -> None:
        sep = self._separate
        space.on_collision(ROBOT, ROBOT, begin=self._begin_robot, separate=sep)
        space.on_collision(ROBOT, HUMAN, begin=self._begin_human, separate=sep)
        space.on_collision(ROBOT, WALL, begin=self._begin_wall, separate=sep)

    def _pair(self, arbiter: pymunk.Arbiter) -> tuple[Key, Key]:
        a, b = arbiter.shapes
        ka = (a.collision_type, self.shape_index.get(a, 0))
        kb = (b.collision_type, self.shape_index.get(b, 0))
        return (ka, kb) if ka <= kb else (kb, ka)

    def _count(self, arbiter: pymunk.Arbiter, column: int) -> None:
        pair = self._pair(arbiter)
        open_contacts = self.touching.get(pair, 0)
        self.touching[pair] = open_contacts + 1
        if open_contacts:
            return
        last = self.separated_at.get(pair)
        if last is not None and self.time - last <= COLLISION_DEBOUNCE:
            return
        for kind, index in pair:
            if kind == ROBOT:
                self.counts[index, column] += 1

    def _separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        pair = self._pair(arbiter)
        left = self.touching.get(pair, 1) - 1
        if left > 0:
            self.touching[pair] = left
            return
        self.touching.pop(pair, None)
        self.separated_at[pair] = self.time

    def snapshot(self) -> tuple[np.ndarray, dict[tuple[Key, Key], float]]:
        """State to restore into a counter on a rebuilt space: pairs in contact now are marked
        as just separated, so the rebuilt space's fresh contact-begins do not count again."""
        separated = dict(self.separated_at)
        for pair in self.touching:
            separated[pair] = self.time
        return self.counts.copy(), separated

    def restore(self, snap: tuple[np.ndarray, dict[tuple[Key, Key], float]], time: float) -> None:
        self.counts, self.separated_at = snap[0].copy(), dict(snap[1])
        self.touching = {}
        self.time = time

    def _begin_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._count(arbiter, 0)

    def _begin_human(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._count(arbiter, 1)

    def _begin_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._count(arbiter, 2)
