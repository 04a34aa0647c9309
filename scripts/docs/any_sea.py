"""The figures of the random-tasks page: a hundred drawn geometries and one turned mission.

    python scripts/docs/any_sea.py                       # writes docs/random/draws.png, turned_225.png and the turned scenarios
    python scripts/docs/any_sea.py --only draws          # the draws only (no mission flown)
    python scripts/docs/any_sea.py --only scenarios      # docs/random/scenarios/straight_turned_{90,180,225}.json

The draws are those of ``random_straight``'s seeds 0-99 (every random task draws the same geometry
for a seed). The turned mission is the paper's straight mission turned by 225 deg about the origin
(``Scenario.turned``), flown by ``dual_robust`` on the MuJoCo REMUS 100, seed 0. Exit code 0 when
written, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "random"
TURNS_DEG = (90.0, 180.0, 225.0)
"""The turns of the paper's straight mission the benchmark page compares with the unturned one."""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", choices=("draws", "turned", "scenarios"), default=None)
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("MUJOCO_GL", "egl")
    from plumesim.evaluation.plots import geometry_draws_figure
    from plumesim.mission.registry import get_scenario

    if args.only in (None, "draws"):
        path = geometry_draws_figure(get_scenario("random_straight"), range(100), OUT / "draws.png",
                                     title="random tasks: the geometry of seeds 0-99")  # fmt: skip
        print(f"wrote {path}")
    if args.only in (None, "scenarios"):
        from plumesim.mission.scenario_files import save_scenario

        for angle in TURNS_DEG:
            turned = dataclasses.replace(get_scenario("straight").turned(angle), name=f"straight_turned_{angle:g}")
            print(f"wrote {save_scenario(OUT / 'scenarios' / f'{turned.name}.json', turned)}")
    if args.only in (None, "turned"):
        import tasks
        from plumesim.evaluation.plots import trajectory_figure
        from plumesim.mission.missions import run_mission
        from plumesim.mission.policy import PlannerPolicy

        scenario = dataclasses.replace(get_scenario("straight").turned(225.0), name="straight turned 225 deg")
        env = tasks.load("straight", seed=0, scenario=scenario)
        policy = PlannerPolicy("dual_robust", scenario=scenario)
        summary, recorder = run_mission(env, policy, task=scenario.name, strategy="dual_robust", seed=0)
        result = (
            f"declared {summary['error_m']:.1f} m off at {summary['t_declared_s']:.0f} s"
            if summary["declared"]
            else "no declaration"
        )
        path = trajectory_figure(recorder.arrays(), recorder.planner_log.to_dict(), summary, OUT / "turned_225.png",
                                 plume=env.physics.plume, area=scenario.area.vertices,
                                 title=f"{scenario.name} / dual_robust / seed 0: {result}")  # fmt: skip
        print(f"wrote {path}: {result}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
