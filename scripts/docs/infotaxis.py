"""The figure of the infotaxis page: the belief over one mission, a few snapshots over the trajectory.

    python scripts/docs/infotaxis.py                          # writes docs/infotaxis/belief.png
    python scripts/docs/infotaxis.py --task random_meander --seed 1003 --out /tmp/belief.png
    python scripts/docs/infotaxis.py --vehicle kinematic      # the point vehicle: minutes, not tens of them

One mission of ``infotaxis`` on the MuJoCo REMUS 100 or the kinematic point vehicle (default
``random_straight``, tuning seed 1000).
Each panel is the plume frame (x along the prior f_dir) at one moment: the track so far (grey, red
where either sensor detected), the particles (darker: heavier), the true source (star) and, in the
last, the declaration with its stated radius. Exit code 0 when written, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "infotaxis" / "belief.png"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="random_straight")
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--panels", type=int, default=4, help="snapshots, the last at the end (2-6)")
    parser.add_argument("--vehicle", choices=("mujoco", "kinematic"), default="mujoco")
    parser.add_argument(
        "--verify-pattern", choices=("crossflow", "line"), default=None, help="the declaration's test (default: the config's)"
    )
    args = parser.parse_args(argv)
    if not 2 <= args.panels <= 6:
        parser.error(f"--panels = {args.panels}: must be in [2, 6]")
    sys.path.insert(0, str(ROOT))
    from plumesim.mission.registry import SCENARIOS
    from plumesim.validation import SEED_MAX

    if args.task not in SCENARIOS:
        parser.error(f"--task = {args.task!r}: must be one of {', '.join(SCENARIOS)}")
    if not 0 <= args.seed <= SEED_MAX:
        parser.error(f"--seed = {args.seed}: must be in [0, {SEED_MAX}]")
    if args.out.suffix != ".png" or (not args.out.parent.exists() and not args.out.parent.parent.exists()):
        parser.error(f"--out = {args.out}: must be a .png in an existing folder (or one level below one)")
    os.environ.setdefault("MUJOCO_GL", "egl")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    import tasks
    from plumesim.atomic import atomic_path
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.planner import InfotaxisConfig

    config = InfotaxisConfig() if args.verify_pattern is None else InfotaxisConfig(verify_pattern=args.verify_pattern)

    snaps = []

    def watch(planner):  # each episode's new belief: copy it every 30 s
        search = planner.search
        step = search.step

        def watched(ctx, inp):
            out = step(ctx, inp)
            if not snaps or inp.time_s - snaps[-1][0] >= 30.0:
                b = search.belief
                snaps.append((inp.time_s, b.x.copy(), b.y.copy(), b.weights.copy()))
            return out

        search.step = watched

    if args.vehicle == "mujoco":
        env = tasks.load(args.task, seed=args.seed)
        policy = PlannerPolicy("infotaxis", config, control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
        planner = policy.planner
        reset = planner.reset

        def reset_then_watch():
            reset()
            watch(planner)

        planner.reset = reset_then_watch
        summary, recorder = run_mission(env, policy, task=args.task, strategy="infotaxis", seed=args.seed)
    else:
        from plumesim.mission import kinematic

        made = []
        make = kinematic.make_planner

        def make_and_watch(strategy, config):  # the harness makes its planner: watch the one it makes
            planner = make(strategy, config)
            made.append(planner)
            watch(planner)
            return planner

        kinematic.make_planner = make_and_watch
        try:
            summary, recorder = kinematic.run_kinematic_mission(args.task, "infotaxis", args.seed, config)
        finally:
            kinematic.make_planner = make
        planner = made[0]
    b = planner.belief
    snaps.append((summary["sim_time_s"], b.x.copy(), b.y.copy(), b.weights.copy()))
    frame = planner.frame
    arrays = recorder.arrays()
    track = np.array([frame.to_plume(p) for p in arrays["position_xy"]])
    hit = arrays["detect_left"] | arrays["detect_right"]
    times = arrays["time_s"]
    source = frame.to_plume(summary["source_true"])
    picks = [snaps[int(round(i))] for i in np.linspace(0, len(snaps) - 1, args.panels)]
    fig, axes = plt.subplots(1, args.panels, figsize=(4.2 * args.panels, 4.6), constrained_layout=True)
    lo = np.min(track, axis=0) - 30.0
    hi = np.max(track, axis=0) + 30.0
    lo, hi = np.minimum(lo, np.array(source) - 60.0), np.maximum(hi, np.array(source) + 60.0)
    for ax, (t, x, y, w) in zip(axes, picks):
        upto = times <= t
        ax.plot(track[upto, 0], track[upto, 1], "-", color="0.6", lw=0.7)
        ax.plot(track[upto & hit, 0], track[upto & hit, 1], ".", color="tab:red", ms=2)
        order = np.argsort(w)
        ax.scatter(x[order], y[order], c=w[order] / w.max(), cmap="Blues", vmin=0.0, vmax=1.0, s=3, lw=0)
        ax.plot(*source, "*", color="gold", mec="k", ms=13)
        ax.plot(*track[upto][-1], "^", color="k", ms=6)
        ax.set_title(f"t = {t:.0f} s", fontsize=10)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("along f_dir (m)")
    axes[0].set_ylabel("across (m)")
    if summary["declared"]:
        ex, ey = frame.to_plume(summary["source_estimate"])
        r = summary["evidence"]["radius_m"]
        last = axes[-1]
        last.plot(ex, ey, "x", color="m", ms=9, mew=2)
        last.add_patch(plt.Circle((ex, ey), r, fill=False, color="m", lw=1.2))
        inset = last.inset_axes([0.55, 0.55, 0.42, 0.42])
        t, x, y, w = picks[-1]
        near = np.hypot(x - ex, y - ey) < 15.0
        inset.scatter(x[near], y[near], c=w[near] / w.max(), cmap="Blues", vmin=0.0, vmax=1.0, s=2, lw=0)
        inset.plot(*source, "*", color="gold", mec="k", ms=10)
        inset.plot(ex, ey, "x", color="m", ms=7, mew=2)
        inset.add_patch(plt.Circle((ex, ey), r, fill=False, color="m", lw=1.0))
        inset.set_xlim(ex - 10, ex + 10)
        inset.set_ylim(ey - 10, ey + 10)
        inset.set_aspect("equal")
        inset.tick_params(labelsize=6)
        result = f"declared {summary['error_m']:.1f} m off at {summary['t_declared_s']:.0f} s, stated radius {r:.1f} m"
    else:
        result = "no declaration"
    fig.suptitle(f"{args.task} / infotaxis / seed {args.seed} / {args.vehicle} vehicle: {result}", fontsize=11)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    print(f"wrote {args.out}: {result}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
