"""Stable-Baselines3 on Gymnasium's vector environments (plumesim.learn.sb3) and the training example's smoke run.

Skipped where the extra ``learn`` (stable-baselines3, PyTorch) is not installed; the slow test installs it.
"""

import importlib.util
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
HAVE_SB3 = importlib.util.find_spec("stable_baselines3") is not None and importlib.util.find_spec("torch") is not None
needs_sb3 = pytest.mark.skipif(
    not HAVE_SB3, reason="stable-baselines3 and torch are not installed (pip install -e '.[gym,learn]')"
)
EXAMPLE = ROOT / "examples" / "learn_ppo.py"
SMOKE = ["train", "--steps", "256", "--n-steps", "64", "--envs", "2"]
"""A few hundred decisions of the example's training (PPO's rollouts of 64 a vector environment)."""


def short_env():
    from plumesim.learn import learner_env

    return learner_env("random_straight", n_stack=2, freeze_plume=True, time_limit_s=3.0, reward="progress")


@needs_sb3
def test_the_adapter_resets_ended_episodes_as_sb3_expects():
    import gymnasium

    from plumesim.learn.sb3 import SB3VecEnv

    vector = gymnasium.vector.SyncVectorEnv([short_env] * 2, autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP)
    env = SB3VecEnv(vector)
    env.seed(10_000)
    obs = env.reset()
    assert obs.shape == (2, env.observation_space.shape[0])
    assert env.get_attr("episode_seed") == [10_000, 10_001]
    for k in range(3):  # 3 s episodes of 1 s decisions
        obs, rewards, dones, infos = env.step(np.zeros((2, 2), dtype=np.float32))
    assert dones.tolist() == [True, True] and rewards.dtype == np.float32
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] and info["end_reason"] == "time_limit" and info["seed"] == 10_000 + i
        assert info["terminal_observation"].shape == obs[i].shape
        assert not np.array_equal(info["terminal_observation"], obs[i])  # obs is the next episode's first
    assert env.get_attr("episode_seed") == [[10_000, 1], [10_001, 1]]
    env.close()
    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnv(gymnasium.vector.SyncVectorEnv([short_env]))


@needs_sb3
def test_the_example_trains_a_few_hundred_steps_and_its_policy_flies(tmp_path):
    import runpy

    example = runpy.run_path(str(EXAMPLE))  # its functions, in this process
    out = tmp_path / "ppo"
    assert example["main"]([*SMOKE, "--vector", "sync", "--out", str(out)]) == 0
    settings = json.loads((out / "training.json").read_text())
    assert settings["timesteps"] >= 256 and settings["train_seed"] == 10_000 and (out / "monitor.csv").is_file()
    from plumesim.learn.sb3 import SB3Policy

    policy = pickle.loads(pickle.dumps(SB3Policy(out / "model.zip")))
    from plumesim.learn import learner_env

    flying = learner_env("random_straight", n_stack=settings["n_stack"], freeze_plume=True, time_limit_s=5.0)
    obs, _ = flying.reset(seed=0)
    action = policy(obs)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)
    assert policy(obs).tolist() == action.tolist()  # deterministic
    pickle.dumps(policy)  # still picklable once loaded
    # A bad argument is refused before anything is built.
    with pytest.raises(SystemExit) as stop:
        example["main"](["train", "--steps", "0", "--out", str(tmp_path / "x")])
    assert stop.value.code == 2 and not (tmp_path / "x").exists()


@pytest.mark.slow
def test_the_smoke_run_with_the_extra_installed(tmp_path):
    """The example's smoke run where the extra ``learn`` is installed by pip, beside whatever this environment has."""
    site = tmp_path / "site"
    wanted = ["stable-baselines3"] + ([] if importlib.util.find_spec("torch") else ["torch"])
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--target", str(site), "-c",
                           str(ROOT / "constraints.txt"), *wanted], capture_output=True, text=True, timeout=1800)  # fmt: skip
    if proc.returncode != 0:
        pytest.skip(f"could not install {' '.join(wanted)}: {proc.stderr.strip().splitlines()[-1:]}")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join((str(site), str(ROOT)))}
    out = tmp_path / "ppo"
    run = subprocess.run([sys.executable, str(EXAMPLE), *SMOKE, "--out", str(out), "--vector", "async"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert (out / "model.zip").is_file() and json.loads((out / "training.json").read_text())["timesteps"] >= 256
