"""Options that several commands share: which mission to fly (``--task``, ``--strategy``, ``--seed``)."""

from __future__ import annotations

from plumesim import cli


def add_flight_options(parser: cli.ArgumentParser) -> None:
    """``--task`` (default straight), ``--strategy`` (default dual) and ``--seed`` (default 0)."""
    import tasks
    from plumesim.planner import STRATEGIES

    parser.add_argument("--task", choices=tasks.ALL_TASKS, default="straight")
    parser.add_argument(
        "--strategy",
        choices=STRATEGIES,
        default="dual",
        help="dual: the paper's two chemical sensors; dual_robust: two sensors, past the paper; flow: the flow-sensor baseline",
    )
    parser.add_argument("--seed", type=cli.seed, default=0, help="in [0, 2**32 - 1]")
