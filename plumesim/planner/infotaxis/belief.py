"""``infotaxis``'s belief: weighted particles over the source's position and the flow direction.

The prior is uniform over the operational area (the plume frame's polygon) and over mean flow
directions within ``direction_halfwidth_deg`` of f_dir. Each particle also carries a distribution
over the plume's wander about its mean direction, a hidden Markov state that persists over
``wander_time_s``: the windows of one crossing of the plume share it, so a run of misses where a
swung plume was expected counts once, not once a window. Each observation window multiplies every
particle's weight by its likelihood summed over that state
(:func:`~plumesim.planner.infotaxis._kernels.update_log_weights`). When the effective sample size
falls below ``resample_ess`` of the particles they are drawn again (systematic resampling) and
jittered by a Gaussian kernel of Silverman's bandwidth (a regularised particle filter).
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import ConvexArea
from plumesim.planner.infotaxis import _kernels as k
from plumesim.planner.infotaxis.config import InfotaxisConfig
from plumesim.planner.infotaxis.model import model_array, wander_states

__all__ = ["ParticleBelief", "area_planes"]

_MIN_SPREAD = (0.05, 0.05, 1e-3, 1e-3)
"""The jitter's least spread along and across (m), in theta (rad) and log g: a belief collapsed to one point still moves."""


def area_planes(area: ConvexArea) -> np.ndarray:
    """The polygon's edges as outward half-planes (n, 3): ``nx x + ny y <= o`` inside."""
    v = np.asarray(area.vertices, dtype=float)
    edges = np.roll(v, -1, axis=0) - v
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.hypot(edges[:, 0], edges[:, 1])[:, None]
    return np.column_stack([normals, np.einsum("ij,ij->i", normals, v)])


def _inside(planes: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return (planes[:, :2] @ np.stack([x, y]) - planes[:, 2:3] <= 0.0).all(axis=0)


class _History:
    """Every observation window: its sub-points (x, y, v), where each window's points start, its centre and
    radius, its hit and its stay (the wander's persistence since the window before)."""

    def __init__(self):
        self.x, self.y, self.v = np.empty(1024), np.empty(1024), np.empty(1024)
        self.offsets = np.zeros(257, dtype=np.int64)
        self.centres = np.empty((256, 3))
        self.hits = np.zeros(256, dtype=np.bool_)
        self.stays = np.empty(256)
        self.n_points = 0
        self.n = 0

    def append(self, wx, wy, wv, centre, hit: bool, stay: float) -> None:
        end = self.n_points + len(wx)
        if end > len(self.x):
            self.x, self.y, self.v = (np.resize(a, 2 * end) for a in (self.x, self.y, self.v))
        if self.n >= len(self.hits):
            size = 2 * len(self.hits)
            self.centres = np.resize(self.centres, (size, 3))
            self.hits, self.stays = np.resize(self.hits, size), np.resize(self.stays, size)
            self.offsets = np.resize(self.offsets, size + 1)
        self.x[self.n_points : end], self.y[self.n_points : end], self.v[self.n_points : end] = wx, wy, wv
        self.centres[self.n], self.hits[self.n], self.stays[self.n] = centre, hit, stay
        self.n += 1
        self.n_points = end
        self.offsets[self.n] = end

    def arrays(self):
        """(x, y, v, offsets, centres, hits, stays) of the windows so far."""
        n, p = self.n, self.n_points
        return self.x[:p], self.y[:p], self.v[:p], self.offsets[: n + 1], self.centres[:n], self.hits[:n], self.stays[:n]


class ParticleBelief:
    """The posterior over (x_s, y_s, theta) in the plume frame, as weighted particles.

    Args:
        config: the strategy's config (model, particle count, direction prior, wander, jitter, seed).
        area: the operational area in the plume frame: the prior's support.

    Attributes:
        x, y, theta: the particles (m, m, rad off the plume frame's x axis).
        g: the model's current speed over each particle's (the particle's current is ``model_current_mps / g``).
        alpha: (particles, states) each particle's distribution over the wander's values ``deltas``.
        log_w: their log weights, up to a constant.
        log_lik: each particle's log-likelihood of every window so far (a jittered copy keeps its parent's).
        n_hits, n_windows: the windows seen, and how many of them were hits.
        n_resamples: how many times the particles were resampled; n_explored: explorers' moves taken.
    """

    def __init__(self, config: InfotaxisConfig, area: ConvexArea):
        self.config = config
        self.area = area
        self.model = model_array(config)
        self.planes = area_planes(area)
        self.theta_max = math.radians(config.direction_halfwidth_deg)
        self.deltas, self.delta_prior = wander_states(config)
        self._cdel, self._sdel = np.cos(self.deltas), np.sin(self.deltas)
        self.rng = np.random.default_rng(config.seed)
        n = config.n_particles
        (x0, x1), (y0, y1) = area.bounds
        xs, ys = np.empty(0), np.empty(0)
        while len(xs) < n:
            u = self.rng.uniform(size=(2 * n, 2))
            cx, cy = x0 + u[:, 0] * (x1 - x0), y0 + u[:, 1] * (y1 - y0)
            keep = _inside(self.planes, cx, cy)
            xs, ys = np.concatenate([xs, cx[keep]]), np.concatenate([ys, cy[keep]])
        self.x, self.y = xs[:n].copy(), ys[:n].copy()
        self.theta = self.rng.uniform(-self.theta_max, self.theta_max, size=n)
        self.log_g_max = math.log(config.speed_spread)
        self.g = np.exp(self.rng.uniform(-self.log_g_max, self.log_g_max, size=n))
        self.alpha = np.tile(self.delta_prior, (n, 1))
        self._trig()
        self.log_w = np.zeros(n)
        self.log_lik = np.zeros(n)
        self.n_hits = 0
        self.n_windows = 0
        self.n_resamples = 0
        self.n_explored = 0
        self.n_redraws = 0
        self.windows: list[tuple[float, float, bool]] = []
        """Every window's centre (plume frame) and whether it was a hit."""
        self.history = _History()

    def _trig(self) -> None:
        self.cos, self.sin = np.cos(self.theta), np.sin(self.theta)

    def set_particles(self, x, y, theta, g=None) -> None:
        """Replace the particles by the hypotheses ``x, y, theta`` (and ``g``, default 1), equally weighted, the
        wander at its prior: a belief set by hand (a test's grid, a figure's)."""
        x, y, theta = (np.array(a, dtype=float).reshape(-1) for a in (x, y, theta))
        n = len(x)
        if len(y) != n or len(theta) != n:
            raise ValueError(f"set_particles: x, y, theta have {n}, {len(y)}, {len(theta)} values: must be as many")
        self.x, self.y, self.theta = x, y, theta
        self.g = np.ones(n) if g is None else np.array(g, dtype=float).reshape(-1)
        self.alpha = np.tile(self.delta_prior, (n, 1))
        self.log_w, self.log_lik = np.zeros(n), np.zeros(n)
        self._trig()

    # --- the posterior --------------------------------------------------------------------
    @property
    def weights(self) -> np.ndarray:
        """The particles' normalised weights."""
        w = np.exp(self.log_w - self.log_w.max())
        return w / w.sum()

    def ess(self) -> float:
        """The effective sample size 1 / sum(w^2)."""
        w = self.weights
        return float(1.0 / np.dot(w, w))

    def update(self, wx, wy, wv, hit: bool, duration_s: float) -> None:
        """Take one observation window: sub-points ``wx, wy`` (plume frame, m) sweeping volumes ``wv`` (m^3),
        a hit when either sensor detected in it, ``duration_s`` after the last one."""
        wx, wy, wv = (np.ascontiguousarray(a, dtype=float) for a in (wx, wy, wv))
        stay = math.exp(-max(duration_s, 0.0) / self.config.wander_time_s)
        cx, cy = float(wx.mean()), float(wy.mean())
        centre = np.array([cx, cy, float(np.hypot(wx - cx, wy - cy).max())])
        k.update_log_weights(
            self.x, self.y, self.cos, self.sin, self.g, self.alpha, self._cdel, self._sdel, self.delta_prior, stay,
            self.log_w, self.log_lik, wx, wy, wv, centre, bool(hit), self.model,
        )  # fmt: skip
        self.log_w -= self.log_w.max()
        self.n_windows += 1
        self.n_hits += bool(hit)
        self.windows.append((cx, cy, bool(hit)))
        self.history.append(wx, wy, wv, centre, bool(hit), stay)
        if self.ess() < self.config.resample_ess * len(self.x):
            self.resample()

    def resample(self) -> None:
        """Systematic resampling; the copies of a particle jittered in its own flow-aligned frame (Silverman's
        bandwidth times ``jitter``, along and across the flow and in direction at most ``jitter_along_m``,
        ``jitter_across_m`` and ``jitter_direction_deg``); then the explorers' moves."""
        cfg = self.config
        w = self.weights
        spread = self._spread(w)
        idx = k.systematic_indices(w, len(w), float(self.rng.uniform()))
        self.x, self.y, self.theta, self.g, self.alpha = self.x[idx], self.y[idx], self.theta[idx], self.g[idx], self.alpha[idx]
        self.log_lik = self.log_lik[idx]
        n = len(idx)
        self.log_w = np.zeros(n)
        copy = np.ones(n, dtype=bool)
        copy[np.unique(idx, return_index=True)[1]] = False
        m = int(copy.sum())
        if m:
            h = (4.0 / 6.0) ** (1.0 / 8.0) * n ** (-1.0 / 8.0) * cfg.jitter
            scale = h * spread
            scale[0] = min(scale[0], cfg.jitter_along_m)
            scale[1] = min(scale[1], cfg.jitter_across_m)
            scale[2] = min(scale[2], math.radians(cfg.jitter_direction_deg))
            z = self.rng.standard_normal((m, 4)) * scale
            th = self.theta[copy]
            nx = self.x[copy] + z[:, 0] * np.cos(th) - z[:, 1] * np.sin(th)
            ny = self.y[copy] + z[:, 0] * np.sin(th) + z[:, 1] * np.cos(th)
            nth, nlg = th + z[:, 2], np.log(self.g[copy]) + z[:, 3]
            keep = (np.abs(nth) <= self.theta_max) & (np.abs(nlg) <= self.log_g_max) & _inside(self.planes, nx, ny)
            sel = np.flatnonzero(copy)[keep]
            self.x[sel], self.y[sel], self.theta[sel], self.g[sel] = nx[keep], ny[keep], nth[keep], np.exp(nlg[keep])
        self._trig()
        self._explore(np.flatnonzero(~copy))
        self.n_resamples += 1

    def _explore(self, originals: np.ndarray) -> None:
        """Propose for ``explore_fraction`` of the particles (drawn at random) a move by a Laplace distance along
        their flow direction and a Gaussian one across it, with a new direction (every other one aimed at the
        last hit, the others turned by a Gaussian of ``explore_direction_deg``), taken by a
        Metropolis-Hastings test against every window so far (resample-move, Gilks and Berzuini 2001):
        hypotheses up- and down-flow of the favoured ones, which a plume's long, thin posterior loses
        first, come back where the evidence allows them."""
        cfg = self.config
        n = min(int(round(cfg.explore_fraction * len(self.x))), len(originals))
        if n == 0 or self.history.n == 0:
            return
        idx = np.sort(self.rng.choice(originals, size=n, replace=False))
        along = self.rng.laplace(0.0, cfg.explore_scale_m, size=n)
        across = self.rng.normal(0.0, 0.25 * cfg.explore_scale_m, size=n)
        log_u = np.log(self.rng.uniform(size=n))
        c, s = self.cos[idx], self.sin[idx]
        nx, ny = self.x[idx] + along * c - across * s, self.y[idx] + along * s + across * c
        nth = self.theta[idx] + self.rng.normal(0.0, math.radians(cfg.explore_direction_deg), size=n)
        wx, wy, wv, offsets, centres, hits, stays = self.history.arrays()
        if hits.any():  # half of them aimed at the last hit: the plume a move must keep explaining
            hx, hy = centres[np.flatnonzero(hits)[-1], :2]
            aim = np.arctan2(hy - ny, hx - nx)
            half = (np.arange(n) % 2 == 0) & ((hx - nx) * np.cos(aim) + (hy - ny) * np.sin(aim) > cfg.explore_scale_m)
            nth[half] = aim[half]
        ok = _inside(self.planes, nx, ny) & (np.abs(nth) <= self.theta_max)
        idx, nx, ny, nth, log_u = idx[ok], nx[ok], ny[ok], nth[ok], log_u[ok]
        if len(idx) == 0:
            return
        box = np.array([nx.min(), nx.max(), ny.min(), ny.max()])
        reach = float(np.abs(nth).max() + np.abs(self.deltas).max())
        use = k.reachable_windows(centres, box, min(reach, 0.5 * math.pi), self.model)
        ll, alpha = k.history_log_likelihood(
            nx, ny, np.cos(nth), np.sin(nth), self.g[idx], self._cdel, self._sdel, self.delta_prior,
            wx, wy, wv, offsets, centres, hits, stays, use, self.model,
        )  # fmt: skip
        floor = self._floor_log_likelihood(use, hits)
        take = log_u < ll + floor - self.log_lik[idx]
        sel = idx[take]
        self.x[sel], self.y[sel], self.theta[sel], self.alpha[sel] = nx[take], ny[take], nth[take], alpha[take]
        self.cos[sel], self.sin[sel] = np.cos(nth[take]), np.sin(nth[take])
        self.log_lik[sel] = ll[take] + floor
        self.n_explored += int(take.sum())

    def redraw(self) -> bool:
        """Draw the belief again from every window so far (an importance sample; False when there was no hit).

        A belief concentrated where the windows refute it cannot move far by its jitter and explorers: all its
        particles lose alike, and their weights relative to each other do not change. ``n_particles``
        hypotheses are proposed from the hits instead: a hit window drawn at random, the source a distance
        up-flow of it drawn from an exponential of mean ``redraw_scale_m`` and across the flow from a Gaussian
        of ``1 m + redraw_width`` times that distance, the direction and the speed from the prior; a tenth of
        them from the prior itself. Each is weighted by its likelihood of every window over the mixture's
        density, then the set is resampled."""
        cfg = self.config
        wx, wy, wv, offsets, centres, hits, stays = self.history.arrays()
        hit_xy = centres[hits, :2]
        if len(hit_xy) == 0:
            return False
        n = cfg.n_particles
        n_prior = n // 10
        (x0, x1), (y0, y1) = self.area.bounds
        th = self.rng.uniform(-self.theta_max, self.theta_max, size=n)
        c, s = np.cos(th), np.sin(th)
        h = self.rng.integers(len(hit_xy), size=n)
        dist = self.rng.exponential(cfg.redraw_scale_m, size=n)
        across = self.rng.standard_normal(n) * (1.0 + cfg.redraw_width * dist)
        x = hit_xy[h, 0] - dist * c - across * s
        y = hit_xy[h, 1] - dist * s + across * c
        x[:n_prior] = self.rng.uniform(x0, x1, size=n_prior)
        y[:n_prior] = self.rng.uniform(y0, y1, size=n_prior)
        ok = _inside(self.planes, x, y)
        x, y, th, c, s = x[ok], y[ok], th[ok], c[ok], s[ok]
        g = np.exp(self.rng.uniform(-self.log_g_max, self.log_g_max, size=len(x)))
        # the mixture's density in (x, y) given theta (the prior's density in theta and log g cancels)
        dx = x[:, None] - hit_xy[None, :, 0]
        dy = y[:, None] - hit_xy[None, :, 1]
        d_up = -(dx * c[:, None] + dy * s[:, None])
        cross = -dx * s[:, None] + dy * c[:, None]
        width = 1.0 + cfg.redraw_width * np.maximum(d_up, 0.0)
        dens = np.where(
            d_up >= 0.0,
            np.exp(-d_up / cfg.redraw_scale_m - 0.5 * (cross / width) ** 2)
            / (cfg.redraw_scale_m * width * math.sqrt(2 * math.pi)),
            0.0,
        ).mean(axis=1)
        q = (1.0 - n_prior / n) * dens + (n_prior / n) / self.area.area_m2
        use = np.ones(len(hits), dtype=np.bool_)
        ll, alpha = k.history_log_likelihood(
            x, y, c, s, g, self._cdel, self._sdel, self.delta_prior, wx, wy, wv, offsets, centres, hits, stays, use, self.model
        )
        self.x, self.y, self.theta, self.g, self.alpha = x, y, th, g, alpha
        self.log_lik = ll
        self.log_w = ll - np.log(q)
        self.log_w -= self.log_w.max()
        self._trig()
        self.resample()
        self.n_redraws += 1
        return True

    def _floor_log_likelihood(self, use: np.ndarray, hits: np.ndarray) -> float:
        """The log-likelihood of the windows left out of ``use``: each reads the false-alarm floor under every
        wander state (a hit's likelihood is the floor, a miss's one less it)."""
        out = ~use
        eps = self.config.false_alarm
        power = self.config.likelihood_power
        return power * (
            int(np.count_nonzero(hits & out)) * math.log(eps) + int(np.count_nonzero(~hits & out)) * math.log(1.0 - eps)
        )

    def _spread(self, w: np.ndarray) -> np.ndarray:
        """The belief's standard deviations along and across its mean flow direction (m), in direction (rad)
        and in log g."""
        mean_th = float(math.atan2(np.dot(w, self.sin), np.dot(w, self.cos)))
        c, s = math.cos(mean_th), math.sin(mean_th)
        coords = (self.x * c + self.y * s, -self.x * s + self.y * c, self.theta, np.log(self.g))
        sd = []
        for a in coords:
            m = float(np.dot(w, a))
            sd.append(math.sqrt(max(float(np.dot(w, (a - m) ** 2)), 0.0)))
        return np.maximum(np.array(sd), _MIN_SPREAD)

    # --- summaries ------------------------------------------------------------------------
    def mean(self) -> tuple[float, float]:
        """The belief's mean source position (m)."""
        w = self.weights
        return (float(np.dot(w, self.x)), float(np.dot(w, self.y)))

    def spread_m(self) -> float:
        """sqrt(var x + var y) of the belief (m)."""
        w = self.weights
        mx, my = float(np.dot(w, self.x)), float(np.dot(w, self.y))
        return math.sqrt(float(np.dot(w, (self.x - mx) ** 2 + (self.y - my) ** 2)))

    def estimate(self, radius_m: float, iterations: int = 3) -> tuple[float, float]:
        """The belief's mode as a mean shift from its mean: the weighted mean of the particles within
        ``radius_m`` of the last estimate, ``iterations`` times."""
        w = self.weights
        ex, ey = self.mean()
        for _ in range(iterations):
            near = (self.x - ex) ** 2 + (self.y - ey) ** 2 <= radius_m * radius_m
            mass = float(w[near].sum())
            if mass <= 0.0:
                break
            ex, ey = float(np.dot(w[near], self.x[near]) / mass), float(np.dot(w[near], self.y[near]) / mass)
        return (ex, ey)

    def mass_within(self, xy, radius_m: float) -> float:
        """The share of the belief within ``radius_m`` of ``xy``."""
        near = (self.x - xy[0]) ** 2 + (self.y - xy[1]) ** 2 <= radius_m * radius_m
        return float(self.weights[near].sum())

    def radius_holding(self, xy, mass: float) -> float:
        """The least radius about ``xy`` that holds ``mass`` of the belief (m)."""
        d = np.hypot(self.x - xy[0], self.y - xy[1])
        order = np.argsort(d, kind="stable")
        cum = np.cumsum(self.weights[order])
        i = int(np.searchsorted(cum, mass * cum[-1]))
        return float(d[order[min(i, len(d) - 1)]])

    def direction(self) -> float:
        """The belief's mean flow direction, wander included (rad, plume frame)."""
        w = self.weights
        th = self.theta + self.alpha @ self.deltas
        return float(math.atan2(np.dot(w, np.sin(th)), np.dot(w, np.cos(th))))

    def sample(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``n`` equally weighted hypotheses (x, y, direction with its wander drawn from the particle's state,
        g) by systematic resampling; the belief itself is unchanged."""
        idx = k.systematic_indices(self.weights, n, float(self.rng.uniform()))
        cum = np.cumsum(self.alpha[idx], axis=1)
        state = np.minimum((cum < self.rng.uniform(size=(n, 1)) * cum[:, -1:]).sum(axis=1), len(self.deltas) - 1)
        return self.x[idx], self.y[idx], self.theta[idx] + self.deltas[state], self.g[idx]

    def cells(self, x, y, cell_m: float) -> np.ndarray:
        """The grid cell of each point (one integer key), the grid anchored at the area's first corner."""
        ox, oy = self.area.vertices[0]
        ix = np.floor((np.asarray(x) - ox) / cell_m).astype(np.int64)
        iy = np.floor((np.asarray(y) - oy) / cell_m).astype(np.int64)
        return ix * 4_000_037 + iy

    def coarse_cells(self, x, y, cell_m: float, per_cell: int) -> tuple[np.ndarray, int, float]:
        """The cells of the points ``x, y``, coarsened by doubling from ``cell_m`` until they hold ``per_cell``
        points on average: (each point's cell 0..n-1, n, the cell's size in m)."""
        size = cell_m
        while True:
            _, inverse = np.unique(self.cells(x, y, size), return_inverse=True)
            n_cells = int(inverse.max()) + 1
            if len(x) / n_cells >= per_cell or n_cells == 1:
                return inverse.astype(np.int64), n_cells, size
            size *= 2.0

    def entropy_bits(self, cell_m: float) -> float:
        """The entropy (bits) of the belief binned on a grid of ``cell_m`` cells."""
        _, inverse = np.unique(self.cells(self.x, self.y, cell_m), return_inverse=True)
        p = np.bincount(inverse, weights=self.weights)
        p = p[p > 0]
        return float(-(p * np.log2(p)).sum())
