"""The plumesim dm_control domain: a REMUS 100 tracing a chemical plume (tasks/plume_tracing.py).

    import tasks
    env = tasks.load("straight", seed=0)          # a dm_control.rl.control.Environment
    time_step = env.reset()

:data:`ALL_TASKS` names the tasks, one per scenario of plumesim.mission.registry.SCENARIOS: the
seed paper's ``straight``, ``meander`` and ``dynamic``, the stress test ``dynamic_strong``, and
their random twins (``random_straight``, ...). docs/guide/tasks.md describes them.
"""

from plumesim.deferred_gl import defer_dm_control_rendering
from plumesim.validation import check_seed_argument

# Before dm_control is imported: with MUJOCO_GL=egl its EGL display opens with the first frame
# asked for, not on import, so a process that never renders never loads Mesa (plumesim.deferred_gl).
defer_dm_control_rendering()

from tasks import plume_tracing  # noqa: E402
from tasks.plume_tracing import SUITE  # noqa: E402

__all__ = ["ALL_TASKS", "SUITE", "load", "make_gym", "plume_tracing"]

ALL_TASKS = tuple(SUITE.keys())
"""The names of the tasks, in the order of plumesim.mission.registry.SCENARIOS."""


def load(task_name: str, seed: int | None = None, **task_kwargs):
    """Build the environment of a task.

    Every argument is checked before anything is built.

    Args:
        task_name: one of :data:`ALL_TASKS`.
        seed: the environment's seed, in [0, 2**32 - 1]: the first episode's plume, current and
            sensor noise. None draws one.
        **task_kwargs: the task's keyword arguments: ``time_limit`` (s; default the scenario's),
            ``flow`` and ``plume`` (objects of the field protocol, plumesim.fields.protocol.Field,
            in place of the built-in fields), ``hydrodynamics`` ('prestero' or 'mujoco'),
            ``scenario`` (a plumesim.mission.scenarios.Scenario in place of the named one),
            ``max_current_mps`` (the fastest current a field may give, 10 m/s), ``timestep_s``
            (the physics step, 0.01 s: ten substeps a 0.1 s control step), ``reward``
            ('outcome' or 'distance') and ``environment_kwargs`` (for dm_control's Environment).

    Returns:
        A ``dm_control.rl.control.Environment`` whose ``task`` is a ``tasks.plume_tracing.PlumeTracing``.

    Raises:
        TypeError: an argument of the wrong type, named.
        ValueError: an unknown task, or a value out of range (a ConfigError naming it).
    """
    if not isinstance(task_name, str):
        raise TypeError(f"task_name = {task_name!r}: must be a str, one of {', '.join(map(repr, ALL_TASKS))}")
    if seed is not None:
        check_seed_argument("tasks.load", "seed", seed)
    if task_name not in SUITE:
        raise ValueError(f"task_name = {task_name!r}: must be one of {', '.join(map(repr, ALL_TASKS))}")
    return SUITE[task_name](random=seed, **task_kwargs)


def make_gym(task_name: str, seed: int | None = None, render_mode: str | None = None, render_config=None, **task_kwargs):
    """Build the Gymnasium environment of a task: plumesim.gym.PlumeTracingGym over :func:`load`.

    The entry point of the ids that ``import plumesim.gym`` registers
    (``gymnasium.make("plumesim/Straight-v0")``). Needs the ``gym`` extra.

    Args:
        task_name: one of :data:`ALL_TASKS`.
        seed: seeds the first episode when ``reset`` is given none.
        render_mode: None, or ``"rgb_array"`` for ``render()``.
        render_config: the frames' plumesim.render.config.RenderConfig; None for the default.
        **task_kwargs: as for :func:`load`.

    Returns:
        A plumesim.gym.PlumeTracingGym.

    Raises:
        TypeError: an argument of the wrong type, named.
        ValueError: an unknown task or render mode, or a value out of range.
    """
    from plumesim.gym import PlumeTracingGym, check_render_mode

    check_render_mode(render_mode)  # before the environment is built
    return PlumeTracingGym(load(task_name, seed=seed, **task_kwargs), render_mode=render_mode, render_config=render_config)
