"""Ocean current fields: uniform and steady, meandering (Farrell et al. 2002), and frozen snapshots.

Every current implements the field protocol of :mod:`plumesim.fields.protocol` (``reset(rng)``,
``step(t=..., dt=...)``, ``sample(points) -> (n, 3)`` m/s in the world frame). The currents
here also offer a *fast path*: ``grid()`` returns a :class:`FlowGrid`, the gridded velocity
that the plume kernel interpolates inside numba without a Python call per particle, and
``grid_version``, an int that changes whenever ``grid()`` would describe another current (the plume
then keeps what it works out from a grid until it changes, ``plumesim.fields._plume_flow``). A
user-defined current without ``grid()`` still works: the plume then calls ``sample()`` once
per step for all its particles; one with ``grid()`` and no ``grid_version`` has its grid read
afresh at every plume move.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from plumesim.fields._flow_kernels import advance_interior, apply_boundary, sample_grid
from plumesim.fields.config import MeanderingFlowConfig
from plumesim.fields.protocol import as_points
from plumesim.validation import ConfigError, all_finite, check_positive, check_vector

__all__ = [
    "FlowGrid",
    "UniformFlow",
    "MeanderingFlow",
    "FrozenFlow",
    "ColouredNoise",
    "current_from_config",
]


class FlowGrid(NamedTuple):
    """A gridded current: ``velocity[i, j]`` is (u, v, w) in m/s at ``(x0 + i dx, y0 + j dy)``.

    Between nodes the current is bilinear, beyond the grid the edge value holds, and it does
    not vary with depth. ``velocity`` is C-contiguous float64 of shape ``(nx, ny, 3)``, with
    nx, ny >= 2; it is valid until the owning flow's next step.
    """

    x0: float
    y0: float
    dx: float
    dy: float
    velocity: np.ndarray

    def sample(self, points) -> np.ndarray:
        """The current at points: bilinear between nodes, the edge value beyond the grid.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n, 3)`` velocities (m/s, world frame).

        Raises:
            ValueError: a point that is not finite, or points of another shape.
        """
        pts = as_points(points)
        if not all_finite(pts):
            raise ValueError("points must be finite")
        out = np.empty_like(pts)
        sample_grid(self.velocity, self.x0, self.y0, self.dx, self.dy, pts, out)
        return out

    def copy(self) -> "FlowGrid":
        """The grid with a copy of its velocity array, valid past the flow's next step.

        Returns:
            The copy.
        """
        return self._replace(velocity=self.velocity.copy())


class UniformFlow:
    """A steady, uniform current.

    Args:
        velocity: (u, v, w) in m/s (world frame, z up).

    Raises:
        ConfigError: ``velocity`` is not 3 finite numbers.
    """

    def __init__(self, velocity=(0.5, 0.0, 0.0)):
        check_vector("UniformFlow", "velocity", velocity, 3)
        self.velocity = np.array(velocity, dtype=float)
        grid_velocity = np.ascontiguousarray(np.broadcast_to(self.velocity, (2, 2, 3)))
        grid_velocity.flags.writeable = False  # the grid never changes (grid_version)
        self._grid = FlowGrid(0.0, 0.0, 1.0, 1.0, grid_velocity)

    grid_version = 0
    """The grid never changes."""

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to draw: the current is deterministic.

        Args:
            rng: unused.
        """

    def step(self, t: float, dt: float) -> None:
        """Nothing evolves.

        Args:
            t: unused.
            dt: unused.
        """

    def sample(self, points) -> np.ndarray:
        """The current at points.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n, 3)`` velocities (m/s, world frame).
        """
        out = np.empty((len(as_points(points)), 3))
        out[:] = self.velocity  # np.tile's rows, without its Python
        return out

    def grid(self) -> FlowGrid:
        """The current as a grid the plume kernel interpolates inside numba (the fast path).

        Returns:
            The :class:`FlowGrid`, valid until the flow's next step.
        """
        return self._grid

    def freeze(self) -> "UniformFlow":
        """Already steady: a copy of itself.

        Returns:
            The copy.
        """
        return UniformFlow(tuple(self.velocity))

    def __repr__(self) -> str:
        return f"UniformFlow(velocity={tuple(float(c) for c in self.velocity)})"


class FrozenFlow:
    """A snapshot of a gridded current that no longer evolves (the paper's static meandering plume).

    Args:
        grid: the current to hold; its velocity is copied.

    Raises:
        ValueError: a velocity array that is not ``(nx, ny, 3)`` with nx, ny >= 2.
        ConfigError: a node spacing that is not positive.
    """

    def __init__(self, grid: FlowGrid):
        velocity = np.ascontiguousarray(grid.velocity, dtype=np.float64)
        if velocity.ndim != 3 or velocity.shape[2] != 3 or min(velocity.shape[:2]) < 2:
            raise ValueError(f"grid.velocity has shape {velocity.shape}: expected (nx, ny, 3) with nx, ny >= 2")
        check_positive("FlowGrid", "dx", grid.dx)
        check_positive("FlowGrid", "dy", grid.dy)
        self._grid = FlowGrid(float(grid.x0), float(grid.y0), float(grid.dx), float(grid.dy), velocity.copy())
        self._grid.velocity.flags.writeable = False

    grid_version = 0
    """A snapshot's grid never changes."""

    def reset(self, rng: np.random.Generator) -> None:
        """A snapshot draws nothing.

        Args:
            rng: unused.
        """

    def step(self, t: float, dt: float) -> None:
        """A snapshot does not evolve.

        Args:
            t: unused.
            dt: unused.
        """

    def sample(self, points) -> np.ndarray:
        """The current at points.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n, 3)`` velocities (m/s, world frame).
        """
        return self._grid.sample(points)

    def grid(self) -> FlowGrid:
        """The current as a grid the plume kernel interpolates inside numba (the fast path).

        Returns:
            The :class:`FlowGrid`, valid until the flow's next step.
        """
        return self._grid

    def freeze(self) -> "FrozenFlow":
        """Already frozen.

        Returns:
            Itself.
        """
        return self


class ColouredNoise:
    """Independent channels of Farrell's second-order coloured noise, integrated exactly.

    Each channel is the output x of ``x'' + 2 zeta omega x' + omega**2 x = G omega**2 w(t)``
    with unit white noise w (Farrell et al. 2002). The state (x, x') is propagated over a step
    dt by the exact discretisation of this linear system: ``s <- Phi s + L n`` with
    ``Phi = expm(A dt)``, ``L L^T = P - Phi P Phi^T`` and ``P`` the stationary covariance
    ``diag(sigma**2, sigma**2 omega**2)``, ``sigma**2 = G**2 omega / (4 zeta)``. The statistics
    therefore hold for any step length (an Euler scheme would bias them).

    Args:
        channels: the number of independent channels.
        gain: G (the output's unit: m/s for a current).
        damping: zeta.
        bandwidth_radps: omega (rad/s).
    """

    def __init__(self, channels: int, gain: float, damping: float, bandwidth_radps: float):
        self.channels = int(channels)
        self.gain = float(gain)
        self.damping = float(damping)
        self.bandwidth_radps = float(bandwidth_radps)
        self.std = self.gain * math.sqrt(self.bandwidth_radps / (4.0 * self.damping))
        self.correlation_time_s = 2.0 * self.damping / self.bandwidth_radps
        self._cov = np.diag([self.std**2, (self.std * self.bandwidth_radps) ** 2])
        self._a = np.array([[0.0, 1.0], [-(self.bandwidth_radps**2), -2.0 * self.damping * self.bandwidth_radps]])
        self._dt = None
        self.state = np.zeros((2, self.channels))
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw the state from the stationary distribution, and keep the generator for the steps.

        Args:
            rng: the generator.
        """
        self._rng = rng
        self.state = np.sqrt(np.diag(self._cov))[:, None] * rng.standard_normal((2, self.channels))

    @property
    def output(self) -> np.ndarray:
        """The noise x of each channel (same unit as the gain: m/s for a current)."""
        return self.state[0]

    def step(self, dt: float) -> None:
        """Propagate every channel by one step, exactly.

        Args:
            dt: the step (s).
        """
        if dt != self._dt:
            self._phi = _expm2(self._a * dt)
            q = self._cov - self._phi @ self._cov @ self._phi.T
            self._chol = _chol2(0.5 * (q + q.T))
            self._dt = dt
        self.state = self._phi @ self.state + self._chol @ self._rng.standard_normal((2, self.channels))


def _expm2(m: np.ndarray) -> np.ndarray:
    """Exact exponential of a real 2x2 matrix (Cayley-Hamilton closed form)."""
    mu = 0.5 * (m[0, 0] + m[1, 1])
    disc = mu * mu - (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])
    s = math.sqrt(abs(disc))
    if disc > 0:
        c, k = math.cosh(s), (math.sinh(s) / s if s > 1e-12 else 1.0)
    else:
        c, k = math.cos(s), (math.sin(s) / s if s > 1e-12 else 1.0)
    return math.exp(mu) * (c * np.eye(2) + k * (m - mu * np.eye(2)))


def _chol2(q: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a symmetric positive semi-definite 2x2 matrix."""
    l11 = math.sqrt(max(q[0, 0], 0.0))
    l21 = q[1, 0] / l11 if l11 > 0 else 0.0
    l22 = math.sqrt(max(q[1, 1] - l21 * l21, 0.0))
    return np.array([[l11, 0.0], [l21, l22]])


class MeanderingFlow:
    """A spatially and temporally varying 2-D current (Farrell et al. 2002; see :class:`MeanderingFlowConfig`).

    Coloured noise at the grid's four corners drives its edges; the interior is advected and
    diffused. Construction advances the flow for ``config.warm_up_s`` so that its interior is
    developed before its clock starts at 0. The grid advances in steps of ``config.timestep_s``;
    a host step of any length accumulates until a grid step is due (the current is held in
    between), so the clock stays exact.

    Args:
        config: the current's grid, noise and mean; None for the default.
        seed: everything is drawn from it (an int, a ``SeedSequence`` or a ``Generator``).
    """

    def __init__(self, config: MeanderingFlowConfig | None = None, *, seed=None):
        self.config = config if config is not None else MeanderingFlowConfig()
        cfg = self.config
        self.x_nodes = np.arange(cfg.x_range_m[0], cfg.x_range_m[1] + 0.5 * cfg.cell_size_m, cfg.cell_size_m)
        self.y_nodes = np.arange(cfg.y_range_m[0], cfg.y_range_m[1] + 0.5 * cfg.cell_size_m, cfg.cell_size_m)
        shape = (len(self.x_nodes), len(self.y_nodes), 3)
        self._velocity = np.zeros(shape)
        self._scratch = np.zeros(shape)
        # Corner order: (x0, y0), (x1, y0), (x0, y1), (x1, y1); channels 0-3 are u, 4-7 are v.
        self.noise = ColouredNoise(8, cfg.noise_gain, cfg.noise_damping, cfg.noise_bandwidth_radps)
        self._ramp_x = np.linspace(0.0, 1.0, shape[0])
        self._ramp_y = np.linspace(0.0, 1.0, shape[1])
        self._mean = np.array(cfg.mean_velocity_mps, dtype=float)
        self.grid_version = 0
        """Counts the grid's changes (every grid step, every reset): see the module docstring."""
        self.reset(np.random.default_rng(seed))

    @property
    def time(self) -> float:
        """The flow clock (s): 0 after reset, advanced by ``step``."""
        return self._time

    def reset(self, rng: np.random.Generator) -> None:
        """A new realisation: corner noise from its stationary law, then ``warm_up_s`` of evolution.

        Args:
            rng: the generator the corner noise is drawn from, now and at every step.
        """
        self.noise.reset(rng)
        # Start the interior from the bilinear blend of the corners; the warm-up develops it.
        corners = self.corner_velocity()
        rx = self._ramp_x[:, None, None]
        ry = self._ramp_y[None, :, None]
        c00, c10, c01, c11 = (corners[k][None, None, :] for k in range(4))
        self._velocity[:, :, :2] = (1 - rx) * (1 - ry) * c00 + rx * (1 - ry) * c10 + (1 - rx) * ry * c01 + rx * ry * c11
        self._velocity[:, :, 2] = 0.0
        self._apply_boundary()
        for _ in range(int(round(self.config.warm_up_s / self.config.timestep_s))):
            self._advance()
        self._time = 0.0
        self._pending = 0.0
        self._new_grid()

    def _new_grid(self) -> None:
        """The grid has changed (its velocity written, or the other buffer's): a new ``FlowGrid`` and version."""
        cfg = self.config
        self._grid = FlowGrid(float(self.x_nodes[0]), float(self.y_nodes[0]), cfg.cell_size_m, cfg.cell_size_m, self._velocity)
        self.grid_version += 1

    def corner_velocity(self) -> np.ndarray:
        """The current at the grid's four corners: the mean plus the coloured noise.

        Returns:
            A (4, 2) array of (u, v) in m/s, corners (x0, y0), (x1, y0), (x0, y1), (x1, y1).
        """
        mean = np.asarray(self.config.mean_velocity_mps, dtype=float)
        out = self.noise.output
        return np.stack([out[:4], out[4:]], axis=1) + mean

    def _apply_boundary(self) -> None:
        """Each edge the linear blend of its corners' :meth:`corner_velocity` (one kernel)."""
        apply_boundary(self._velocity, self.noise.output, self._mean, self._ramp_x, self._ramp_y)

    def _advance(self) -> None:
        cfg = self.config
        dt = cfg.timestep_s
        advance_interior(
            self._velocity,
            self._scratch,
            dt,
            cfg.cell_size_m,
            cfg.cell_size_m,
            0.5 * cfg.diffusivity_m2ps[0],
            0.5 * cfg.diffusivity_m2ps[1],
        )
        self._velocity, self._scratch = self._scratch, self._velocity
        self.noise.step(dt)
        self._apply_boundary()
        self._new_grid()

    def step(self, t: float, dt: float) -> None:
        """Advance the clock, running every grid step that falls due.

        Args:
            t: the host's clock at the start of the step (s); the flow keeps its own.
            dt: the step (s).

        Raises:
            ValueError: ``dt`` is not finite and >= 0.
        """
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt = {dt!r}: must be finite and >= 0")
        self._time += dt
        self._pending += dt
        grid_dt = self.config.timestep_s
        while self._pending >= grid_dt * (1.0 - 1e-9):
            self._advance()
            self._pending -= grid_dt

    def sample(self, points) -> np.ndarray:
        """The current at points.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n, 3)`` velocities (m/s, world frame).
        """
        return self.grid().sample(points)

    def grid(self) -> FlowGrid:
        """The current as a grid the plume kernel interpolates inside numba (the fast path).

        Returns:
            The :class:`FlowGrid`, valid until the flow's next step.
        """
        return self._grid

    def freeze(self) -> FrozenFlow:
        """A snapshot of the current as it is now.

        Returns:
            The :class:`FrozenFlow`.
        """
        return FrozenFlow(self.grid())


def current_from_config(config: MeanderingFlowConfig | None, *, seed=None, speed_mps: float = 0.5, velocity_xy=None):
    """A current described as data.

    Args:
        config: None for a uniform steady flow, or a :class:`MeanderingFlowConfig` (whose own mean
            it flows about).
        seed: the meandering current's seed (an int, a ``SeedSequence`` or a ``Generator``).
        speed_mps: the uniform flow's speed along +x (the paper's straight plume, Figs. 5-7).
        velocity_xy: the uniform flow's (u, v) in m/s, in place of ``speed_mps`` along +x.

    Returns:
        A :class:`UniformFlow` or a :class:`MeanderingFlow`.

    Raises:
        ConfigError: ``config`` is neither.
    """
    if config is None:
        u, v = (speed_mps, 0.0) if velocity_xy is None else velocity_xy
        return UniformFlow((u, v, 0.0))
    if not isinstance(config, MeanderingFlowConfig):
        raise ConfigError("current_from_config.config", config, "must be None (uniform flow) or a MeanderingFlowConfig")
    return MeanderingFlow(config, seed=seed)
