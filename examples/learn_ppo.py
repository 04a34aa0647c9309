"""Train a PPO agent on a random task with the point vehicle, draw its learning curve, evaluate it by the protocol.

    python examples/learn_ppo.py train --out out/ppo                       # 300 000 decisions (docs/guide/learning.md)
    python examples/learn_ppo.py curve --out out/ppo                       # learning_curve.png from the training log
    python examples/learn_ppo.py evaluate --out out/ppo --seeds 0-199      # out/ppo/results.jsonl, as plumesim mc writes
    plumesim report out/ppo/results.jsonl results/random/results.jsonl --out out/report   # beside the planners

Needs the extras ``gym`` and ``learn`` (``pip install -e '.[gym,learn]' -c constraints.txt``). The agent
sees the mission through plumesim.learn.learner_env (the features of plumesim.learn.features, the
last four stacked) and steers the point vehicle by a heading relative to up-flow of its prior, or
declares (plumesim.learn.env). It trains on Gymnasium's vector environments (one process per
environment, ``--vector async``) through plumesim.learn.sb3.SB3VecEnv, on the task's plume frozen
after its spin-up (``--moving-plume`` trains on the plume as it moves, slower by as much as its particles' moves cost) and
with the privileged ``progress`` shaping; the evaluation flies the task's missions as they are, on
the evaluation seeds, with the outcome alone deciding success. Training seeds are 10000 on (each
environment's episodes ``[10000 + i, k]``), apart from the evaluation (0-199) and tuning (1000-1199) seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

TRAIN_SEED = 10_000
INFO_KEYWORDS = ("success", "closest_source_distance_m", "source_distance_m")
"""What the training log keeps of each episode's last info (plumesim.learn.env.KinematicPlumeEnv)."""


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    train = sub.add_parser("train", help="train the agent; writes model.zip, monitor.csv, training.json")
    train.add_argument("--out", type=Path, required=True)
    train.add_argument("--task", default="random_straight")
    train.add_argument("--steps", type=int, default=300_000, help="decisions to train for (all environments together)")
    train.add_argument("--envs", type=int, default=2, help="vector environments")
    train.add_argument("--vector", choices=("async", "sync"), default="async", help="Gymnasium's AsyncVectorEnv or SyncVectorEnv")
    train.add_argument("--n-stack", type=int, default=4)
    train.add_argument("--decision-period", type=float, default=1.0, help="s each action is held")
    train.add_argument("--reward", default="progress", choices=("outcome", "distance", "progress"))
    train.add_argument("--progress-scale", type=float, default=100.0, help="m of progress that pay 1")
    train.add_argument("--moving-plume", action="store_true", help="train on the plume as it moves, not its snapshot")
    train.add_argument("--seed", type=int, default=0, help="the learner's seed (weights, sampling)")
    train.add_argument("--n-steps", type=int, default=1024, help="PPO's rollout per environment")
    curve = sub.add_parser("curve", help="draw learning_curve.png and curve.json from monitor.csv")
    curve.add_argument("--out", type=Path, required=True)
    curve.add_argument("--window", type=int, default=100, help="episodes per rolling mean")
    ev = sub.add_parser("evaluate", help="fly the trained agent on the evaluation seeds; rows into results.jsonl")
    ev.add_argument("--out", type=Path, required=True)
    ev.add_argument("--seeds", default="0-199")
    ev.add_argument("--strategy", default="ppo", help="the agent's name in the results rows")
    ev.add_argument("--workers", type=int, default=1, help="processes (1: in this one)")
    args = parser.parse_args(argv)
    if args.command == "train":
        for name in ("steps", "envs", "n_stack", "n_steps"):
            if getattr(args, name) < 1:
                parser.error(f"--{name.replace('_', '-')} = {getattr(args, name)}: must be >= 1")
    if args.command in ("curve", "evaluate") and not (args.out / "training.json").is_file():
        parser.error(f"--out {args.out}: holds no training.json (run train first)")
    return args


def env_kwargs(settings: dict, training: bool) -> dict:
    """The KinematicPlumeEnv arguments of a run's settings (training.json), for training or for the evaluation."""
    kwargs = {"decision_period_s": settings["decision_period_s"]}
    if training:
        kwargs.update(reward=settings["reward"], progress_scale_m=settings["progress_scale_m"],
                      freeze_plume=not settings["moving_plume"])  # fmt: skip
    return kwargs


def make_env_fn(settings: dict):
    from plumesim.learn import learner_env

    task, n_stack, kwargs = settings["task"], settings["n_stack"], env_kwargs(settings, training=True)
    return lambda: learner_env(task, n_stack=n_stack, **kwargs)


def train(args) -> int:
    import gymnasium
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from plumesim.learn.sb3 import SB3VecEnv

    torch.set_num_threads(1)  # the environments' processes take the cores
    args.out.mkdir(parents=True, exist_ok=True)
    settings = {
        "task": args.task, "steps": args.steps, "envs": args.envs, "vector": args.vector, "n_stack": args.n_stack,
        "decision_period_s": args.decision_period, "reward": args.reward, "progress_scale_m": args.progress_scale,
        "moving_plume": args.moving_plume, "seed": args.seed, "train_seed": TRAIN_SEED, "algorithm": "PPO",
        "ppo": {"n_steps": args.n_steps, "batch_size": 256, "n_epochs": 5, "gamma": 0.995, "gae_lambda": 0.95,
                "learning_rate": 3e-4, "ent_coef": 0.0, "clip_range": 0.2},
        "policy": {"net_arch": [64, 64], "log_std_init": -0.5, "declare_bias": -2.0},
    }  # fmt: skip
    fns = [make_env_fn(settings)] * args.envs
    mode = gymnasium.vector.AutoresetMode.SAME_STEP
    if args.vector == "async":
        vector = gymnasium.vector.AsyncVectorEnv(fns, autoreset_mode=mode, context="spawn")
    else:
        vector = gymnasium.vector.SyncVectorEnv(fns, autoreset_mode=mode)
    env = VecMonitor(SB3VecEnv(vector), filename=str(args.out / "monitor.csv"), info_keywords=INFO_KEYWORDS)
    policy = settings["policy"]
    model = PPO("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **settings["ppo"],
                policy_kwargs={"net_arch": policy["net_arch"], "log_std_init": policy["log_std_init"]})  # fmt: skip
    # After the model, which seeds the environments with its own seed: environment i's episodes are
    # TRAIN_SEED + i, then [TRAIN_SEED + i, k], none of them an evaluation or a tuning seed.
    env.seed(TRAIN_SEED)
    with torch.no_grad():  # the declaration's mean starts well below its threshold 0: a declaration at first is rare
        model.policy.action_net.bias[1] = policy["declare_bias"]
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    settings["wall_time_s"] = round(time.perf_counter() - t0, 1)
    settings["timesteps"] = int(model.num_timesteps)
    model.save(args.out / "model.zip")
    env.close()
    (args.out / "training.json").write_text(json.dumps(settings, indent=2) + "\n")
    print(f"trained {model.num_timesteps} decisions in {settings['wall_time_s']:.0f} s: {args.out / 'model.zip'}")
    return 0


def read_monitor(path: Path):
    import csv

    with open(path) as handle:
        handle.readline()  # the monitor's JSON header
        rows = list(csv.DictReader(handle))
    return [{k: (v == "True" if k == "success" else float(v)) for k, v in row.items()} for row in rows]


def curve(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    episodes = read_monitor(args.out / "monitor.csv")
    if not episodes:
        print(f"{args.out / 'monitor.csv'}: no finished episode yet", file=sys.stderr)
        return 1
    settings = json.loads((args.out / "training.json").read_text())
    steps = np.cumsum([e["l"] for e in episodes])
    w = max(1, min(args.window, len(episodes)))

    def rolling(values):
        values = np.asarray(values, dtype=float)
        return np.convolve(values, np.ones(w) / w, mode="valid")

    x = steps[w - 1 :]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), constrained_layout=True)
    success = 100 * rolling([e["success"] for e in episodes])
    axes[0].plot(x, success, color="tab:green")
    axes[0].set_ylim(0, max(5.0, 1.2 * float(success.max())))
    axes[0].set_ylabel("success (%)")
    axes[1].plot(x, rolling([e["closest_source_distance_m"] for e in episodes]), label="closest approach")
    axes[1].plot(x, rolling([e["source_distance_m"] for e in episodes]), label="at the episode's end")
    axes[1].set_ylabel("distance to the source (m)")
    axes[1].legend()
    axes[2].plot(x, rolling([e["r"] for e in episodes]), color="tab:purple")
    axes[2].set_ylabel(f"episode return ({settings['reward']})")
    for ax in axes:
        ax.set_xlabel("decisions (1 s each)" if settings["decision_period_s"] == 1.0 else "decisions")
        ax.grid(alpha=0.3)
    fig.suptitle(f"PPO on {settings['task']} (point vehicle, training episodes, rolling mean of {w})")
    fig.savefig(args.out / "learning_curve.png", dpi=110)
    # The curve's numbers: each tenth of the training's episodes.
    parts = []
    for chunk in np.array_split(np.arange(len(episodes)), min(10, len(episodes))):
        es = [episodes[i] for i in chunk]
        parts.append({
            "decisions": int(steps[chunk[-1]]), "episodes": len(es),
            "success": sum(e["success"] for e in es) / len(es),
            "closest_m": float(np.mean([e["closest_source_distance_m"] for e in es])),
            "final_m": float(np.mean([e["source_distance_m"] for e in es])),
            "return": float(np.mean([e["r"] for e in es])),
            "length": float(np.mean([e["l"] for e in es])),
        })  # fmt: skip
    (args.out / "curve.json").write_text(json.dumps(parts, indent=1) + "\n")
    print("decisions | episodes | success | closest (m) | final (m) | return | length")
    for p in parts:
        print(f"{p['decisions']:>9} | {p['episodes']:>8} | {100 * p['success']:5.1f} % | {p['closest_m']:11.1f} | "
              f"{p['final_m']:9.1f} | {p['return']:6.2f} | {p['length']:6.0f}")  # fmt: skip
    print(f"wrote {args.out / 'learning_curve.png'} and {args.out / 'curve.json'}")
    return 0


def evaluate(args) -> int:
    from plumesim.evaluation.batch import parse_seeds
    from plumesim.evaluation.statistics import summarize
    from plumesim.learn import evaluate_agent
    from plumesim.learn.sb3 import SB3Policy

    settings = json.loads((args.out / "training.json").read_text())
    policy = SB3Policy(args.out / "model.zip", settings["algorithm"])
    t0 = time.perf_counter()
    rows = evaluate_agent(policy, args.out / "results.jsonl", strategy=args.strategy, task=settings["task"],
                          seeds=parse_seeds(args.seeds), n_stack=settings["n_stack"], env_kwargs=env_kwargs(settings, False),
                          backend="serial" if args.workers == 1 else "local", workers=args.workers)  # fmt: skip
    for s in summarize(rows):
        err = "-" if s["error_mean_m"] is None else f"{s['error_mean_m']:.1f} m"
        t = "-" if s["t_declared_mean_s"] is None else f"{s['t_declared_mean_s']:.0f} s"
        print(f"{s['task']} {s['strategy']} ({s['vehicle']}): {s['successes']}/{s['n']} successes "
              f"({100 * s['ci95_low']:.0f}-{100 * s['ci95_high']:.0f} %), {s['declared']} declared, mean error {err}, "
              f"mean t_declared {t}; {s['failed_runs']} failed")  # fmt: skip
    ok = [r for r in rows if r["status"] == "ok"]
    ends = {}
    for r in ok:
        reason = (r["end_reason"] or "unknown").split(":")[0]
        ends[reason] = ends.get(reason, 0) + 1
    met = sum(r["t_first_detection_s"] is not None for r in ok)
    print(f"met the plume in {met}/{len(ok)}; ended by " + ", ".join(f"{k} {v}" for k, v in sorted(ends.items())))
    print(f"{len(rows)} missions in {time.perf_counter() - t0:.0f} s: {args.out / 'results.jsonl'}")
    return 0


def main(argv=None) -> int:
    args = parse_args(argv)
    return {"train": train, "curve": curve, "evaluate": evaluate}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
