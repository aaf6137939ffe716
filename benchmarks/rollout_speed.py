"""
Env steps per second of HMFP against SB3 PPO at the same rollout settings (issue on the walker target).

    python benchmarks/rollout_speed.py --env BipedalWalker-v3 --warmup 12288 --measure 20480

Every variant takes the ``env`` entry of ``--hyperparams`` (default ``hyperparams/hmfp.yml``: n_envs,
n_steps, PPO epochs and batch, network sizes, VecNormalize), one torch thread, and is timed over
``--measure`` env steps after ``--warmup`` untimed steps (past ``learning_starts``, so that the off-policy
loop runs in every timed rollout):

- ``ppo``: SB3's PPO with the entry's PPO arguments (what HMFP is without its off-policy half);
- ``hmfp_0``: HMFP with ``n_off_policy_updates=0`` (PPO plus replay feeding: the feeder's cost);
- ``hmfp_64``: the paper's 64 off-policy updates per rollout;
- ``hmfp``: the entry as tuned.

Variants run one after the other in this process, so run it on an otherwise idle machine. Prints a table
and writes ``benchmarks/results/rollout_speed_<env>_<yml file stem>.json``.
"""

import argparse
import inspect
import json
import pathlib
import time

import torch as th
from stable_baselines3 import PPO

from sb3_hmfp import HMFP
from sb3_hmfp.config import DEFAULT_HYPERPARAMS, load_entry, normalize_kwargs, to_hmfp_kwargs
from sb3_hmfp.walker import make_envs

#: HMFP-only constructor arguments, dropped for SB3's PPO.
OFF_POLICY_KEYS = set(inspect.signature(HMFP.__init__).parameters) - set(inspect.signature(PPO.__init__).parameters)


def make_model(variant: str, env_id: str, seed: int, hyperparams: str | pathlib.Path = DEFAULT_HYPERPARAMS):
    entry = load_entry(env_id, hyperparams)
    kwargs = to_hmfp_kwargs(entry)
    env = make_envs(env_id, int(entry.get("n_envs", 1)), seed, normalize_kwargs(entry), training=True)
    if variant == "ppo":
        kwargs = {key: value for key, value in kwargs.items() if key not in OFF_POLICY_KEYS}
        kwargs["policy_kwargs"] = dict(kwargs.get("policy_kwargs", {}))
        net_arch = kwargs["policy_kwargs"].get("net_arch")
        if isinstance(net_arch, dict):
            kwargs["policy_kwargs"]["net_arch"] = {key: net_arch[key] for key in ("pi", "vf") if key in net_arch}
        return PPO(entry.get("policy", "MlpPolicy"), env, seed=seed, **kwargs)
    if variant == "hmfp_0":
        kwargs["n_off_policy_updates"] = 0
    elif variant == "hmfp_64":
        kwargs["n_off_policy_updates"] = 64
    return HMFP(entry.get("policy", "MlpPolicy"), env, seed=seed, **kwargs)


def time_variant(variant: str, env_id: str, warmup: int, measure: int, seed: int, hyperparams: str) -> dict:
    model = make_model(variant, env_id, seed, hyperparams)
    model.learn(warmup)
    start, steps = time.perf_counter(), model.num_timesteps
    model.learn(measure, reset_num_timesteps=False)
    seconds = time.perf_counter() - start
    return {"variant": variant, "steps": model.num_timesteps - steps, "seconds": seconds,
            "steps_per_second": (model.num_timesteps - steps) / seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="BipedalWalker-v3")
    parser.add_argument("--variants", nargs="+", default=["ppo", "hmfp_0", "hmfp_64", "hmfp"])
    parser.add_argument("--warmup", type=int, default=12_288, help="untimed env steps first (past learning_starts)")
    parser.add_argument("--measure", type=int, default=20_480, help="timed env steps")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hyperparams", default=str(DEFAULT_HYPERPARAMS), help="yml file with the env's entry")
    parser.add_argument("--output", default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    rows = [
        time_variant(variant, args.env, args.warmup, args.measure, args.seed, args.hyperparams) for variant in args.variants
    ]
    ppo = next((row["steps_per_second"] for row in rows if row["variant"] == "ppo"), None)
    print(f"\n{args.env} ({args.hyperparams}): env steps/s at the same rollout settings (one torch thread)\n")
    print("| variant | env steps/s | ratio to ppo |")
    print("| --- | --- | --- |")
    for row in rows:
        ratio = f"{row['steps_per_second'] / ppo:.2f}" if ppo else "—"
        print(f"| {row['variant']} | {row['steps_per_second']:.0f} | {ratio} |")
    stem = pathlib.Path(args.hyperparams).stem
    output = pathlib.Path(args.output or f"benchmarks/results/rollout_speed_{args.env}_{stem}.json")
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(json.dumps({"args": vars(args), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
