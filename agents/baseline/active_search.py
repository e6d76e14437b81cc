"""Active search for a ball not in view: where to look next, from what has been looked at.

Greedy next-best-view over a :class:`~agents.baseline.seen_map.SeenMap`: every few ticks (and
whenever the current view is reached) the candidates are scored by

    (not-yet-seen area they bring into view) / (time to get there and turn + overhead)

and the best is taken unless the current goal still scores within ``hysteresis`` of it (so the
goal does not flip between two near-equal views every re-choice). The candidates are

* **turns on the spot**, left or right by multiples of 45 degrees up to ``2 pi - fov``: their gain
  is every unseen cell within range that the wedge sweeps over (not yet in view), their time the
  angle over the turn rate: a ball behind the robot is found by turning first, which is cheapest;
* **view poses** on a lattice over the pitch (``spacing`` apart, ``n_headings`` headings each):
  their gain is the unseen cells in the wedge at that pose, their time the walk there at the
  reference speed plus the turns to face the way and then the view heading.

The walk goes through the controller's DAVG + cf-MPC pipeline (so the search avoids bodies);
view poses inside a keep-out circle are not candidates. The ``overhead`` (s) keeps a tiny turn
from scoring infinitely and stands for the time lost starting and stopping. When every cell has
been seen and no ball was found (missed, occluded, or moved), the map is cleared and the search
starts over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.baseline.seen_map import SeenMap, shadowed, wedge_mask
from planners.geometry import wrap_angle


@dataclass
class SearchParams:
    """Timing model and choice settings of :class:`ActiveSearch` (validated by the config).

    :ivar speed: walking speed for the travel time [m/s], > 0.
    :ivar walk_turn_rate: turn rate of the reference before a walk [rad/s], > 0.
    :ivar turn_rate: turn rate on the spot while scanning [rad/s], > 0.
    :ivar spacing: lattice spacing of the view positions [m], > 0.
    :ivar n_headings: headings per view position, >= 1.
    :ivar overhead: time added to every candidate's cost [s], > 0.
    :ivar hysteresis: keep the current goal unless another scores this much better (0.25:
        25 %), >= 0.
    :ivar period: re-choose at least this often [s], > 0.
    :ivar arrive: distance counting as "at the view position" [m], > 0.
    :ivar inset: view positions stay this far inside the lines [m], >= 0.
    :ivar mark_every: mark the map on every this many ticks, >= 1 (2 halves the cost; at 20 Hz
        and 2 rad/s a sweep still keeps each cell in view for ~7 marks).
    :ivar occlusion: a view pose's gain counts only the unseen cells not in the shadow of a
        known body (perceived or remembered) as seen from that pose; off: every unseen cell in
        its wedge (a view behind a body scores as if the body were not there).
    :ivar walk_gain: a view pose's gain also counts the unseen cells the camera sweeps on the
        straight walk there (facing the walk, at its middle and its end).
    """

    speed: float = 1.2
    walk_turn_rate: float = 1.5
    turn_rate: float = 2.0
    spacing: float = 1.5
    n_headings: int = 8
    overhead: float = 0.5
    hysteresis: float = 0.25
    period: float = 0.5
    arrive: float = 0.3
    inset: float = 0.5
    mark_every: int = 2
    occlusion: bool = False
    walk_gain: bool = False


TURN_STEP = math.pi / 4  # rad, granularity of the on-the-spot turn candidates
DONE_TURN = 0.05  # rad, a turn with less left than this is done


class ActiveSearch:
    """State of one search: the seen map, the current goal, when it was chosen.

    :param seen_map: the map of looked-at cells (its fov/range are the marking view).
    :param params: the timing model and choice settings.
    """

    def __init__(self, seen_map: SeenMap, params: SearchParams | None = None) -> None:
        self.map = seen_map
        self.params = p = params or SearchParams()
        half_l = 0.5 * seen_map.shape[0] * seen_map.cell - p.inset
        half_w = 0.5 * seen_map.shape[1] * seen_map.cell - p.inset
        xs = _centred_lattice(half_l, p.spacing)
        ys = _centred_lattice(half_w, p.spacing)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        pts = np.column_stack((gx.ravel(), gy.ravel()))
        heads = np.asarray(wrap_angle(2.0 * np.pi * np.arange(p.n_headings) / p.n_headings))
        self._positions = pts  # (p, 2): candidate c stands at position c // n_headings
        #: (c, 3) candidate view poses (x, y, heading).
        self.candidates = np.column_stack(
            (np.repeat(pts, len(heads), axis=0), np.tile(heads, len(pts)))
        )
        # (c, n) float32 wedge of each candidate over the cells: gains are one mat-vec.
        self._views = np.stack(
            [
                wedge_mask(seen_map.centres, c, seen_map.fov, seen_map.view_range)
                for c in self.candidates
            ]
        ).astype(np.float32)
        angles = TURN_STEP * np.arange(1, int((2 * np.pi - seen_map.fov) / TURN_STEP + 1e-9) + 1)
        self._turns = np.concatenate((angles, -angles))  # signed turn candidates [rad]
        self.reset()

    def reset(self) -> None:
        self.map.reset()
        self.goal: int | None = None  # candidate index, or None
        self._turn_left: float | None = None  # signed remaining turn on the spot [rad]
        self._last_heading: float | None = None
        self._chosen_at = -math.inf
        self.choices = 0  # how many times a goal was (re)chosen: for tests and stats
        self._ticks = -1  # so the first tick marks

    # --------------------------------------------------------------------------- per tick
    def step(
        self,
        pose: np.ndarray,
        now: float,
        occluders: np.ndarray | None = None,
        keep_out: np.ndarray | None = None,
    ) -> tuple[np.ndarray | None, float]:
        """Mark the view, then either a point to walk to (``(xy, 0.0)``) or a turn on the spot
        (``(None, omega)``, omega signed [rad/s])."""
        self._ticks += 1
        if self._ticks % self.params.mark_every == 0:
            self.map.mark(pose, occluders)
        theta = float(pose[2])
        if self._turn_left is not None and self._last_heading is not None:
            left = self._turn_left - math.remainder(theta - self._last_heading, 2 * math.pi)
            self._turn_left = None if left * np.sign(self._turn_left) <= DONE_TURN else left
        self._last_heading = theta
        idle = self.goal is None and self._turn_left is None
        if idle or now - self._chosen_at >= self.params.period:
            self._choose(pose, now, keep_out, occluders)
        for _ in range(2):  # on arrival: turn to the view, or (already facing it) choose again
            if self.goal is None:
                break
            target = self.candidates[self.goal]
            if math.hypot(target[0] - pose[0], target[1] - pose[1]) > self.params.arrive:
                return target[:2], 0.0
            self.goal = None
            turn = math.remainder(target[2] - theta, 2 * math.pi)
            if abs(turn) > DONE_TURN:
                self._turn_left = turn
                break
            self._choose(pose, now, keep_out, occluders)
        return None, math.copysign(self.params.turn_rate, self._turn_left or 1.0)

    # --------------------------------------------------------------------------- choosing
    def turn_gains(self, pose: np.ndarray, unseen: np.ndarray) -> np.ndarray:
        """Unseen cells (count) swept by each signed turn of ``self._turns`` from ``pose``,
        excluding those already in view."""
        m = self.map
        c = m.centres[unseen]
        dx, dy = c[:, 0] - pose[0], c[:, 1] - pose[1]
        near = np.hypot(dx, dy) <= m.view_range
        b = wrap_angle(np.arctan2(dy[near], dx[near]) - pose[2])
        half = 0.5 * m.fov
        left = np.mod(b + half, 2 * np.pi)  # 0 at the right edge of the view, sweeping left
        right = np.mod(half - b, 2 * np.pi)
        edges = np.abs(self._turns) + m.fov
        left.sort()
        right.sort()
        out = np.where(
            self._turns > 0,
            np.searchsorted(left, edges, side="right") - np.searchsorted(left, m.fov, side="right"),
            np.searchsorted(right, edges, side="right")
            - np.searchsorted(right, m.fov, side="right"),
        )
        return out.astype(float)

    def _scores(
        self, pose: np.ndarray, keep_out: np.ndarray | None, occluders: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Scores [m^2/s] of the turn candidates and of the view poses."""
        p, m = self.params, self.map
        unseen = ~m.seen
        area = m.cell_area
        turn_time = np.abs(self._turns) / p.turn_rate
        # Cells behind the bodies around the robot stay hidden however it turns here (and those
        # found hidden from here on many ticks: the bodies that hid them may be out of view).
        here = unseen & ~m.hopeless
        idx = np.flatnonzero(here)
        here[idx[shadowed(m.centres[idx], pose, occluders)]] = False
        turn_score = self.turn_gains(pose, here) * area / (turn_time + p.overhead)
        gains = self._views @ unseen.astype(np.float32)
        if p.walk_gain:
            gains = self._with_walk(pose, unseen)
        cand = self.candidates
        dx, dy = cand[:, 0] - pose[0], cand[:, 1] - pose[1]
        dist = np.hypot(dx, dy)
        way = np.arctan2(dy, dx)
        turns = np.abs(wrap_angle(way - pose[2])) + np.abs(wrap_angle(cand[:, 2] - way))
        # Close by, the walk is a shuffle: only the turn to the view counts.
        turns = np.where(dist > p.arrive, turns, np.abs(wrap_angle(cand[:, 2] - pose[2])))
        time = dist / p.speed + turns / p.walk_turn_rate + p.overhead
        view_score = gains * area / time
        if keep_out is not None and len(keep_out):
            k = np.asarray(keep_out, dtype=float).reshape(-1, 3)
            d2 = (cand[:, None, 0] - k[None, :, 0]) ** 2 + (cand[:, None, 1] - k[None, :, 1]) ** 2
            view_score[(d2 < k[None, :, 2] ** 2).any(axis=1)] = 0.0
        if p.occlusion and occluders is not None and len(occluders):
            view_score = self._occlude(view_score, unseen, occluders)
        return turn_score, view_score

    def _occlude(
        self, view_score: np.ndarray, unseen: np.ndarray, occluders: np.ndarray
    ) -> np.ndarray:
        """The view scores with occlusion, by branch and bound over the view positions:
        occlusion only lowers a score, so positions are scored in the order of their best
        unoccluded score until none left can beat the best occluded one (the current goal's
        position is always scored, for the hysteresis). Positions left unscored keep their
        unoccluded score, which is no higher than the best: the choice is exact."""
        n_head = self.params.n_headings
        bound = view_score.reshape(-1, n_head).max(axis=1)  # (p,)
        order = np.argsort(-bound, kind="stable")
        if self.goal is not None:
            mine = self.goal // n_head
            order = np.concatenate(([mine], order[order != mine]))
        out = view_score.copy()
        final = self._views @ unseen.astype(np.float32)
        scale = np.divide(
            view_score,
            final,
            where=(view_score > 0) & (final > 0),
            out=np.zeros_like(view_score),
        )  # score per unseen cell in view
        best, batch = 0.0, 4
        for start in range(0, len(order), batch):
            pos = order[start : start + batch]
            if start and bound[pos].max() <= best:
                break
            rows = (pos[:, None] * n_head + np.arange(n_head)).ravel()
            out[rows] = self._occluded_gains(unseen, occluders, pos).ravel() * scale[rows]
            best = max(best, float(out[rows].max()))
        return out

    def _with_walk(self, pose: np.ndarray, unseen: np.ndarray) -> np.ndarray:
        """(c,) unseen cells in each view pose's wedge or in the wedges facing the walk there
        at its middle and its end."""
        m, p = self.map, self.params
        idx = np.flatnonzero(unseen)
        c = m.centres[idx]
        d = self._positions - pose[:2]
        way = np.arctan2(d[:, 1], d[:, 0])
        cw, sw = np.cos(way)[:, None], np.sin(way)[:, None]
        cos_half = math.cos(0.5 * m.fov)
        walk = np.zeros((len(d), len(idx)), dtype=bool)
        for f in (0.5, 1.0):
            rx = c[None, :, 0] - (pose[0] + f * d[:, 0])[:, None]
            ry = c[None, :, 1] - (pose[1] + f * d[:, 1])[:, None]
            r = np.hypot(rx, ry)
            walk |= (r <= m.view_range) & (rx * cw + ry * sw >= r * cos_half)
        walk[np.hypot(d[:, 0], d[:, 1]) <= p.arrive] = False  # no walk: the turn only
        seen_there = (self._views[:, idx] > 0) | np.repeat(walk, p.n_headings, axis=0)
        return seen_there.sum(axis=1).astype(np.float32)

    def _occluded_gains(
        self, unseen: np.ndarray, occluders: np.ndarray, positions: np.ndarray | None = None
    ) -> np.ndarray:
        """(p, n_headings) unseen cells in the wedges at the view ``positions`` (indices; None:
        all) that no body hides from there."""
        pos = np.arange(len(self._positions)) if positions is None else np.asarray(positions)
        n_head = self.params.n_headings
        idx = np.flatnonzero(unseen)
        if not len(idx):
            return np.zeros((len(pos), n_head))
        hidden = shadowed_from(self.map.centres[idx], self._positions[pos], occluders)  # (p, u)
        open_ = (~hidden).astype(np.float32)
        views = self._views.reshape(-1, n_head, self._views.shape[1])[pos][:, :, idx]
        return np.einsum("phu,pu->ph", views, open_)

    def _choose(
        self,
        pose: np.ndarray,
        now: float,
        keep_out: np.ndarray | None,
        occluders: np.ndarray | None = None,
    ) -> None:
        turn_score, view_score = self._scores(pose, keep_out, occluders)
        if max(turn_score.max(initial=0.0), view_score.max(initial=0.0)) <= 0.0:
            self.map.reset()  # all looked at, no ball: it was missed or has moved; start over
            turn_score, view_score = self._scores(pose, keep_out, occluders)
        current = 0.0
        if self._turn_left is not None:
            k = int(np.argmin(np.abs(self._turns - self._turn_left)))
            current = turn_score[k]
        elif self.goal is not None:
            current = view_score[self.goal]
        # (-1, -inf): no candidate of that kind (a view wider than 315 degrees has no turns)
        best_turn, top_turn = _best(turn_score)
        best_view, top_view = _best(view_score)
        best = max(top_turn, top_view)
        self._chosen_at = now
        if (self._turn_left is not None or self.goal is not None) and best <= current * (
            1.0 + self.params.hysteresis
        ):
            return
        self.choices += 1
        if best_turn >= 0 and top_turn >= top_view:
            self._turn_left, self.goal = float(self._turns[best_turn]), None
        elif best_view >= 0:
            self._turn_left, self.goal = None, best_view
            self.map.forget_hidden()  # from the next view, what was hidden here may show


class LostBall:
    """Whether the last-known ball has been refuted: its place was in view (inside the marking
    wedge and not in a perceived body's shadow) on ``looks`` ticks since the ball was last
    seen, and the ball was not detected there. Until the ball is seen again, the controller
    searches instead of walking to the stale estimate.

    :param fov: full view angle the check uses [rad].
    :param view_range: range the check uses [m].
    :param looks: ticks in view without a detection that refute it, >= 1.
    """

    def __init__(self, fov: float, view_range: float, looks: int) -> None:
        self.fov, self.view_range, self.looks = float(fov), float(view_range), int(looks)
        self.reset()

    def reset(self) -> None:
        self.refuted: np.ndarray | None = None  # the refuted last-known position
        self._count = 0

    def update(
        self,
        target: np.ndarray | None,
        visible: bool,
        pose: np.ndarray,
        occluders: np.ndarray | None = None,
    ) -> bool:
        """True while the last-known ball ``target`` is refuted (search instead)."""
        if target is None or visible:
            self.reset()
            return False
        xy = np.asarray(target, dtype=float)[:2]
        if self.refuted is not None and np.array_equal(self.refuted, xy):
            return True
        self.refuted = None
        pt = xy[None, :]
        if (
            wedge_mask(pt, pose, self.fov, self.view_range)[0]
            and not shadowed(pt, pose, occluders)[0]
        ):
            self._count += 1
            if self._count >= self.looks:
                self.refuted = xy.copy()
                return True
        return False


def shadowed_from(points: np.ndarray, origins: np.ndarray, bodies: np.ndarray) -> np.ndarray:
    """(o, n) which ``points`` (n, 2) are hidden from each of ``origins`` (o, 2) by one of
    ``bodies`` (k, 3): :func:`~agents.baseline.seen_map.shadowed` for many origins at once."""
    b = np.asarray(bodies, dtype=float).reshape(-1, 3)
    b = b[np.isfinite(b).all(axis=1)]
    if not len(b):
        return np.zeros((len(origins), len(points)), dtype=bool)
    rel_p = points[None, :, :] - origins[:, None, :]  # (o, n, 2)
    rel_b = b[None, :, :2] - origins[:, None, :]  # (o, k, 2)
    d_p = np.hypot(rel_p[..., 0], rel_p[..., 1])  # (o, n)
    d_b = np.hypot(rel_b[..., 0], rel_b[..., 1])  # (o, k)
    edge = np.sqrt(np.maximum(d_b * d_b - b[None, :, 2] ** 2, 0.0))
    dot = np.einsum("onj,okj->onk", rel_p, rel_b)
    hidden = (dot > d_p[..., None] * edge[:, None, :]) & (d_b[:, None, :] < d_p[..., None])
    return hidden.any(axis=2)


def _best(scores: np.ndarray) -> tuple[int, float]:
    if len(scores) == 0:
        return -1, -math.inf
    k = int(np.argmax(scores))
    return k, float(scores[k])


def _centred_lattice(half: float, spacing: float) -> np.ndarray:
    """Points ``spacing`` apart, symmetric about 0, within ``[-half, half]``."""
    n = math.floor(2 * half / spacing + 1e-9) + 1
    return (np.arange(n) - 0.5 * (n - 1)) * spacing
