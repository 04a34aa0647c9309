"""The Lagrangian particle random-walk plume: the paper's plume model (section IV, its refs [9], [10]).

Particles are released at the source, advected by the current at their positions, spread by a
random walk with per-axis eddy diffusivities (variance 2 K dt per axis per step), optionally rise
as a buoyant plume (Morton, Taylor and Turner 1956), and are removed when they leave the domain
or outgrow the maximum age.

What a sensor reads (``sample``) is set by ``PlumeConfig.sensing_kernel``: the tracer mass in a
small sphere around the point over its volume (``'sphere'``), or the Gaussian puff field of
Farrell et al. (2002) (``'gaussian'``), in which two points 0.2 m apart see the gradient of the
puffs near them. A spatial hash of the particles (a counting sort, O(N), rebuilt when a query
needs it) finds the particles near a point. The sensors' small queries are answered instead from
the particles each move gathers near them (:mod:`plumesim.fields._plume_near`), with the same
result bit for bit; ``near_queries`` and ``hash_queries`` count the two.
The queries themselves are :class:`plumesim.fields._plume_sampling.PlumeSampling`, which the plume
inherits.

The equations (the puff kernel, the buoyant rise) are in docs/guide/fields.md, "The Lagrangian plume".
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np

from plumesim.fields import _plume_kernels as K
from plumesim.fields import _plume_reference as R
from plumesim.fields._plume_clock import move_due
from plumesim.fields._plume_flow import FlowReader
from plumesim.fields._plume_near import NearSet, next_pow2
from plumesim.fields._plume_sampling import PlumeSampling, puff_normaliser
from plumesim.fields.config import SPIN_UP_METHODS, PlumeConfig
from plumesim.fields.protocol import as_points, check_field
from plumesim.fields.spinup import closed_form_obstacle, draw_closed_form
from plumesim.validation import check_choice

__all__ = [
    "LagrangianPlume",
    "PlumeCapacityWarning",
    "SPIN_UP_METHODS",
    "closed_form_obstacle",
    "developed_plume",
    "puff_normaliser",
]

"""Salt of the closed-form spin-up's random stream (distinct from the steps' and the releases')."""


class PlumeCapacityWarning(RuntimeWarning):
    """The plume reached ``max_particles`` and dropped its oldest particles to keep releasing."""


class LagrangianPlume(PlumeSampling):
    """A 3-D Lagrangian particle plume in a current (field protocol: ``reset``, ``step``, ``sample``).

    ``flow`` is any current (see :mod:`plumesim.fields.flow`); one with ``grid()`` is read inside
    the kernel (one velocity when the grid is the same everywhere, a uniform current; else
    bilinear), any other is sampled at every particle once per step. The plume advances the flow it was
    built with (in :meth:`step` and :meth:`spin_up`: the particles move with the current at the
    start of the step, then the current advances) and exposes it as ``plume.flow``;
    :meth:`reset` restarts the particles only, never the flow. Everything random comes from
    ``seed``: the same seed gives the same particles, bit for bit, whatever the number of numba
    threads.

    Args:
        config: the plume's source, diffusivity, domain, sensing and capacity.
        flow: the current it is carried by, a field of the protocol.
        seed: an int, a ``SeedSequence`` or a ``Generator``.
        backend: ``'numba'``, or ``'numpy'`` for the vectorised NumPy version of the same step
            (for tests and the benchmark).

    Raises:
        TypeError: ``config`` is not a PlumeConfig, or ``flow`` not a field.
        ConfigError: an unknown backend.
    """

    def __init__(self, config: PlumeConfig, flow, *, seed=None, backend: str = "numba"):
        if not isinstance(config, PlumeConfig):
            raise TypeError(f"config = {config!r}: must be a PlumeConfig")
        check_field("flow", flow)
        check_choice("LagrangianPlume", "backend", backend, ("numba", "numpy"))
        self.config = config
        self.flow = flow
        self.backend = backend
        cap = config.max_particles
        self._pos = np.zeros((cap, 3))
        self._age = np.zeros(cap)
        self._cell = np.zeros(cap, dtype=np.uint64)
        self._removed = np.zeros(cap, dtype=np.int64)
        self._removed_count = np.zeros((cap + K.CHUNK - 1) // K.CHUNK, dtype=np.int64)
        self._starts = np.zeros(next_pow2(max(cap, 64)) + 1, dtype=np.int64)
        self._order = np.zeros(cap, dtype=np.int64)
        self._source = np.array(config.source, dtype=float)
        self._diffusivity = np.array(config.diffusivity, dtype=float)
        box = np.asarray(config.domain, dtype=float)
        self._box = box.ravel().copy()
        self._inv_h = 1.0 / config.hash_cell_m
        self._cell_box = np.floor(box * self._inv_h).astype(np.int64).ravel()
        self._rise = self._rise_parameters(config)
        self._puff_scale = config.particle_mass_g / puff_normaliser(config.puff_sigma_m, config.puff_cutoff_sigmas)
        """g/m^3 per unit of the puff sum (:meth:`puff_concentration`); the config is frozen."""
        self._near = NearSet(cap, self._inv_h, self._cell_box)
        self._flow_reader = FlowReader(self._source)
        self._amp_dt = self._amp = None  # the turbulent step's amplitudes, sqrt(6 K dt), for the last move's dt
        self.reset(np.random.default_rng(seed))

    @staticmethod
    def _rise_parameters(cfg: PlumeConfig) -> np.ndarray:
        """(c43, z_v, a_v, height) of the buoyant-rise law in the module docstring; c43 = 0 when not buoyant."""
        if cfg.buoyancy_flux_m4ps3 <= 0:
            return np.zeros(4)
        alpha = cfg.entrainment_coefficient
        c = (25.0 * cfg.buoyancy_flux_m4ps3 / (48.0 * math.pi * alpha**2)) ** (1.0 / 3.0)
        z_v = 5.0 * cfg.source_diameter / (12.0 * alpha)
        a_v = 0.75 * z_v ** (4.0 / 3.0) / c
        return np.array([4.0 * c / 3.0, z_v, a_v, cfg.rise_height_m])

    # ----------------------------------------------------------------------------- state
    def reset(self, rng: np.random.Generator) -> None:
        """Empty the plume and restart its clock; the flow is left as it is.

        Args:
            rng: the generator the plume's stream of random words is keyed from.
        """
        self._key = int(rng.integers(0, 2**64, dtype=np.uint64))
        self._n = 0
        self.time = 0.0
        self.ages_time_s = 0.0
        self.step_count = 0
        self._remainder = 0.0
        self._pending = 0.0
        self.dropped_particles = 0
        self.capacity_events = 0
        self._warned = False
        self._frozen = False
        self._hash_valid = False
        self._near.moved()
        self.near_queries = 0
        """Queries answered from the particles gathered near the last queries (see :meth:`sample`)."""
        self.hash_queries = 0
        """Queries answered through the spatial hash of every particle."""

    # The full hash and the near set both describe the particles as they are: whatever changes
    # the particles sets ``_hash_valid = False``, which voids the near set too.
    @property
    def _hash_valid(self) -> bool:
        return self._full_hash_valid

    @_hash_valid.setter
    def _hash_valid(self, value: bool) -> None:
        self._full_hash_valid = bool(value)
        if not value:
            self._near.valid = False

    @property
    def n_particles(self) -> int:
        """The number of live particles."""
        return self._n

    def __len__(self) -> int:
        return self._n

    def _live(self, array: np.ndarray) -> np.ndarray:
        view = array[: self._n]
        view.flags.writeable = False
        return view

    @property
    def positions(self) -> np.ndarray:
        """The live particles, (N, 3) world metres (a read-only view, valid until the next step)."""
        return self._live(self._pos)

    @property
    def ages(self) -> np.ndarray:
        """Age of each live particle (s) at :attr:`ages_time_s`, in the order of :attr:`positions`
        (read-only view). The particles move every ``update_interval_s`` and not while frozen, so
        between moves :attr:`time` runs ahead of ``ages_time_s``: ``ages_time_s - ages`` is each
        particle's release instant."""
        return self._live(self._age)

    @property
    def particle_mass_g(self) -> float:
        """The tracer mass each particle carries (g)."""
        return self.config.particle_mass_g

    def set_particles(self, positions, ages=None) -> None:
        """Replace the live particles (for tests and benchmarks).

        Args:
            positions: an ``(n, 3)`` array of world positions (m).
            ages: each particle's age (s), or one for all; None for 0.

        Raises:
            ValueError: more than ``max_particles`` particles, or points of another shape.
        """
        pts = as_points(positions)
        if len(pts) > self.config.max_particles:
            raise ValueError(f"{len(pts)} particles: more than max_particles = {self.config.max_particles}")
        n = len(pts)
        self._pos[:n] = pts
        self._age[:n] = 0.0 if ages is None else np.broadcast_to(np.asarray(ages, dtype=float), (n,))
        self._n = n
        self.ages_time_s = self.time
        self._hash_valid = False

    # ------------------------------------------------------------------------- freezing
    @property
    def frozen(self) -> bool:
        """True while the plume is a static snapshot."""
        return self._frozen

    def freeze(self) -> None:
        """Make the plume a static snapshot (the paper's static meandering scenario, section IV).

        Steps then advance the clock only: particles no longer move or release, and the flow the
        plume advances is held too, so that nothing in the environment evolves.
        """
        self._frozen = True

    def unfreeze(self) -> None:
        """Let the plume move again after :meth:`freeze`."""
        self._frozen = False

    # -------------------------------------------------------------------------- stepping
    def step(self, dt: float, t: float | None = None) -> None:
        """Advance the plume and its flow by one step.

        The particles move every ``update_interval_s``; a shorter step advances the clock until
        a move is due.

        Args:
            dt: the step (s).
            t: the host's clock at the start of the step, accepted for the field protocol
                (``step(t=..., dt=...)``) and not used: the plume keeps its own clock,
                :attr:`time`, which also counts the spin-up.
        """
        move = move_due(self, dt)
        if move:
            self._advance(move)

    def spin_up(self, duration: float, dt: float = 1.0, method: str = "stepped") -> None:
        """Develop the plume before a mission.

        A closed-form plume that would outgrow ``max_particles`` is stepped instead (the cap's
        drop-the-oldest rule depends on the history).

        Args:
            duration: the development time (s).
            dt: the step of the stepped spin-up (s; coarser than a mission's is fine). For the
                closed form, the interval at which the stepped plume would have looked for
                particles outside the domain.
            method: ``'stepped'`` moves it in steps of at most ``dt``; ``'closed_form'`` draws it
                in one pass with the same statistics (:mod:`plumesim.fields._spinup_kernels`), for a
                fresh plume in a uniform steady current only; ``'auto'`` draws it when it can and
                steps otherwise.

        Raises:
            ValueError: a duration or step that is not finite and positive; ``'closed_form'``
                for a plume that cannot be drawn (saying why).
            ConfigError: an unknown method.
        """
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(f"duration = {duration!r}: must be finite and >= 0")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r}: must be finite and > 0")
        check_choice("LagrangianPlume.spin_up", "method", method, SPIN_UP_METHODS)
        steps = math.ceil(duration / dt - 1e-9)
        if method != "stepped" and steps > 0:
            why = self._closed_form_obstacle()
            if why is None:
                monitor_dt = max(duration / steps, self.config.update_interval_s)
                if draw_closed_form(self, duration, monitor_dt):
                    return
            elif method == "closed_form":
                raise ValueError(f"spin_up(method='closed_form'): {why}")
        for _ in range(steps):
            self.step(duration / steps)

    def _closed_form_obstacle(self) -> str | None:
        if self._n or self.step_count or self.time or self._frozen:
            return "the closed form develops a fresh plume only (reset, not stepped, not frozen)"
        return closed_form_obstacle(self.config, self.flow)

    def _advance(self, dt: float, near: NearSet | None = None) -> None:
        """Move by ``dt``, release, step the flow; gather for ``near`` (default the plume's own; a ``PlumeView``'s)."""
        cfg = self.config
        near = self._near if near is None else near
        n = self._n
        flow = self.flow
        terms = self._flow_reader.terms(flow)  # the grid's terms, kept while the grid is the same (_plume_flow)
        if terms.grid is not None:
            source_velocity = terms.source_velocity
            pvel = self._pos[:0]
        else:
            velocity = np.asarray(flow.sample(np.vstack([self._pos[:n], self._source])), dtype=float)
            pvel, source_velocity = np.ascontiguousarray(velocity[:n]), velocity[n]
        if dt != self._amp_dt:
            self._amp, self._amp_dt = np.sqrt(6.0 * self._diffusivity * dt), dt
        amp = self._amp
        key = K.step_key(self._key, self.step_count)
        reflect = cfg.vertical_boundary == "reflect"
        self._hash_valid = False  # the particles move: the full hash and the near set are void
        near.valid = False
        if self.backend == "numba":
            nchunks = (n + K.CHUNK - 1) // K.CHUNK
            gather = near.gather_box(dt)
            use_threads = n >= cfg.parallel_min_particles and numba.get_num_threads() > 1
            kernel = K.step_particles if use_threads else K.step_particles_serial
            kernel(
                self._pos,
                self._age,
                n,
                dt,
                amp,
                terms.mode,
                terms.uvel,
                terms.corners,
                terms.gridp,
                pvel,
                self._box,
                cfg.max_age,
                self._rise,
                reflect,
                key,
                self._inv_h,
                gather,
                self._removed,
                self._removed_count,
                near.near,
                near.count,
            )
            removed_count = self._removed_count[:nchunks]
            moves = near.moves(removed_count, gather)
            m = K.compact(self._pos, self._age, n, self._removed, removed_count, K.CHUNK, moves)
            self._n = m
            events = self.capacity_events
            self._release(dt, source_velocity)
            if near.gathering(gather) and self.capacity_events == events:  # a capacity drop reorders: gather nothing
                near.index(self._pos, m, self._n, moves, gather, nchunks)
        else:
            new = R.step_reference(
                self._pos[:n],
                self._age[:n],
                dt,
                amp,
                terms.grid,
                pvel,
                self._box,
                cfg.max_age,
                self._rise,
                reflect,
                key,
                uniform=terms.uniform,
            )
            pos, age = R.compact_reference(*new[:2], new[2])
            n = len(age)
            self._pos[:n], self._age[:n] = pos, age
            self._n = n
            self._release(dt, source_velocity)
        near.moved()
        flow.step(t=self.time - dt, dt=dt)
        self.step_count += 1
        self.ages_time_s = self.time

    def _release(self, dt: float, source_velocity: np.ndarray) -> None:
        cfg = self.config
        total = self._remainder + cfg.release_rate * dt
        count = int(total)
        self._remainder = total - count
        cap = cfg.max_particles
        if self._n + count > cap:
            self._make_room(self._n + count - cap)
            count = min(count, cap)
        key = K.step_key(self._key, self.step_count, K.RELEASE_SALT)
        radius = 0.5 * cfg.source_diameter
        n = self._n
        if self.backend == "numba":
            self._n = K.release(
                self._pos, self._age, n, count, self._source, radius, dt, source_velocity, self._diffusivity, self._rise, key
            )
        else:
            pos, age = R.release_reference(count, self._source, radius, dt, source_velocity, self._diffusivity, self._rise, key)
            self._pos[n : n + count], self._age[n : n + count] = pos, age
            self._n = n + count

    def _make_room(self, k: int) -> None:
        """Drop the ``k`` oldest particles (all of them if k exceeds the count), counting and warning."""
        n = self._n
        k = min(k, n)
        if k > 0:
            oldest = np.sort(np.argpartition(self._age[:n], n - k)[n - k :]).astype(np.int64)
            self._n = K.compact(
                self._pos, self._age, n, oldest, np.array([k], dtype=np.int64), 0, np.zeros((0, 2), dtype=np.int64)
            )
            self._hash_valid = False
        self.dropped_particles += k
        self.capacity_events += 1
        if not self._warned:
            self._warned = True
            warnings.warn(
                f"LagrangianPlume reached max_particles = {self.config.max_particles} at t = {self.time:.1f} s: "
                f"dropping the oldest particles to keep the source releasing (see plume.dropped_particles)",
                PlumeCapacityWarning,
                stacklevel=5,  # _make_room <- _release <- _advance <- step <- its caller
            )

    def __repr__(self) -> str:
        return f"LagrangianPlume(n_particles={self._n}, time={self.time:.1f} s, frozen={self._frozen}, flow={self.flow!r})"


def developed_plume(
    *,
    seed=None,
    config: PlumeConfig | None = None,
    spin_up_s: float = 1200.0,
    dt: float = 1.0,
    current_mps: float = 0.5,
    current_xy=None,
    flow_config=None,
    flow=None,
    freeze: bool = False,
    spin_up_method: str = "stepped",
):
    """Build a plume and spin it up, ready for a mission.

    The flow and the plume get their own child streams of ``seed``.

    Args:
        seed: an int, a ``SeedSequence`` or a ``Generator``.
        config: the plume; None for the default PlumeConfig.
        spin_up_s: the development time (s).
        dt: the stepped spin-up's step (s).
        current_mps: a uniform current's speed along +x (m/s), where ``current_xy`` is None.
        current_xy: a uniform current's (u, v) (m/s).
        flow_config: a MeanderingFlowConfig for a meandering current; None for a uniform one.
        flow: any current field to use instead (``current_mps``, ``current_xy`` and
            ``flow_config`` then do not apply); it is reset with the flow's stream.
        freeze: freeze the plume after its spin-up (the paper's meandering run uses a static
            plume, section IV, Fig. 8).
        spin_up_method: as :meth:`LagrangianPlume.spin_up`.

    Returns:
        The :class:`LagrangianPlume`; its current is ``plume.flow``.

    Raises:
        ConfigError: an unknown spin-up method or a bad config.
        ValueError: a spin-up the method cannot do.
    """
    from plumesim.fields.flow import current_from_config

    check_choice("developed_plume", "spin_up_method", spin_up_method, SPIN_UP_METHODS)
    flow_seq, plume_seq = np.random.SeedSequence(seed).spawn(2)
    if flow is None:
        flow = current_from_config(flow_config, seed=flow_seq, speed_mps=current_mps, velocity_xy=current_xy)
    else:
        flow.reset(np.random.default_rng(flow_seq))
    plume = LagrangianPlume(config if config is not None else PlumeConfig(), flow, seed=plume_seq)
    plume.spin_up(spin_up_s, dt=dt, method=spin_up_method)
    if freeze:
        plume.freeze()
    return plume
