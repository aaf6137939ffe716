"""
Ablation: how mu_theta(s) is bounded for the Q-gradient (``mu_bound``), on Pendulum-v1.

    python benchmarks/mu_bound_ablation.py --seeds 0 1 2 --n-timesteps 15000

Pendulum's best policy saturates the torque, so the Gaussian mean is pushed to and past the bounds:
the case where the choice matters. Prints a table and writes ``benchmarks/results/mu_bound_pendulum.json``.
"""

import argparse
import json
import pathlib
import time

import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_hmfp import HMFP
from sb3_hmfp.config import load_entry, to_hmfp_kwargs


def run(mu_bound: str, seed: int, n_timesteps: int, eval_every: int) -> dict:
    th.set_num_threads(1)
    entry = load_entry("Pendulum-v1")
    model = HMFP(
        "MlpPolicy",
        make_vec_env("Pendulum-v1", n_envs=entry["n_envs"], seed=seed),
        seed=seed,
        **dict(to_hmfp_kwargs(entry), mu_bound=mu_bound),
    )
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=1000 + seed)
    curve, start = [], time.monotonic()
    while model.num_timesteps < n_timesteps:
        model.learn(eval_every, reset_num_timesteps=False)
        mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
        curve.append((model.num_timesteps, float(mean)))
    return {"mu_bound": mu_bound, "seed": seed, "curve": curve, "final": curve[-1][1], "seconds": time.monotonic() - start}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--variants", nargs="+", default=["clip", "tanh", "none"])
    parser.add_argument("--n-timesteps", type=int, default=15_000)
    parser.add_argument("--eval-every", type=int, default=5_000)
    parser.add_argument("--output", default="benchmarks/results/mu_bound_pendulum.json")
    args = parser.parse_args()
    runs = []
    for variant in args.variants:
        for seed in args.seeds:
            runs.append(run(variant, seed, args.n_timesteps, args.eval_every))
            print(runs[-1]["mu_bound"], seed, [round(r) for _, r in runs[-1]["curve"]], flush=True)
    print(f"\n| mu_bound | return at each eval (mean over {len(args.seeds)} seeds) | final mean ± std |")
    print("| --- | --- | --- |")
    for variant in args.variants:
        curves = np.array([[r for _, r in run_["curve"]] for run_ in runs if run_["mu_bound"] == variant])
        means = ", ".join(f"{x:.0f}" for x in curves.mean(0))
        print(f"| {variant} | {means} | {curves[:, -1].mean():.0f} ± {curves[:, -1].std():.0f} |")
    pathlib.Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.output).write_text(json.dumps({"args": vars(args), "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
