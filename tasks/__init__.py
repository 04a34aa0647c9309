"""The plumesim dm_control domain: a REMUS 100 tracing a chemical plume (tasks/plume_tracing.py).

    import tasks
    env = tasks.load("straight", seed=0)          # a dm_control.rl.control.Environment
    time_step = env.reset()

``tasks.ALL_TASKS`` names the tasks: the seed paper's three scenarios, ``straight``,
``meander`` and ``dynamic``, and the stress test ``dynamic_strong`` (the dynamic scenario at
its preset's full amplitude). Keyword arguments go to the task: ``time_limit`` (s), ``flow``
and ``plume`` (any object implementing plumesim.fields.protocol.Field, in place of the built-in
fields), ``hydrodynamics`` ('prestero' or 'mujoco'), ``scenario`` (a
plumesim.mission.scenarios.Scenario replacing the named one's values), ``max_current_mps`` (the
fastest current a field may give, 10 m/s), ``timestep_s`` (the physics step, 0.01 s: ten substeps
a 0.1 s control step; 0.02 s halves them, see assets/remus100/README.md, "Time step") and ``environment_kwargs``.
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


def load(task_name: str, seed: int | None = None, **task_kwargs):
    """The environment of ``task_name`` (one of :data:`ALL_TASKS`), seeded with ``seed``.

    Checked before anything is built: a wrong type raises ``TypeError`` naming the argument; a
    seed outside [0, 2**32 - 1], an unknown task or a bad value ``ValueError`` (ConfigError).
    """
    if not isinstance(task_name, str):
        raise TypeError(f"task_name = {task_name!r}: must be a str, one of {', '.join(map(repr, ALL_TASKS))}")
    if seed is not None:
        check_seed_argument("tasks.load", "seed", seed)
    if task_name not in SUITE:
        raise ValueError(f"task_name = {task_name!r}: must be one of {', '.join(map(repr, ALL_TASKS))}")
    return SUITE[task_name](random=seed, **task_kwargs)


def make_gym(task_name: str, seed: int | None = None, render_mode: str | None = None, render_config=None, **task_kwargs):
    """The Gymnasium environment of ``task_name`` (plumesim.gym.PlumeTracingGym over :func:`load`).

    The entry point of the ids ``import plumesim.gym`` registers (``gymnasium.make("plumesim/Straight-v0")``);
    ``seed`` seeds the first episode when ``reset`` is given none.
    """
    from plumesim.gym import PlumeTracingGym, check_render_mode

    check_render_mode(render_mode)  # before the environment is built
    return PlumeTracingGym(load(task_name, seed=seed, **task_kwargs), render_mode=render_mode, render_config=render_config)
