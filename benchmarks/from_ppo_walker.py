"""
From a PPO walker that does not yet walk well, how many more env steps does ``HMFP.from_ppo`` need to reach 300
on BipedalWalker-v3, against PPO going on alone?

    python benchmarks/from_ppo_walker.py --seeds 0 1 --work-dir ../from_ppo_models

For each seed: PPO with rl-zoo's shipped BipedalWalker-v3 config (32 envs, VecNormalize) trains
``--pretrain-steps``; from that checkpoint, (a) PPO goes on with the same config and (b) ``HMFP.from_ppo`` goes on
with the shipped HMFP ``BipedalWalker-v3`` entry's hyperparameters (8 envs, its rollout length, epochs, gamma and
off-policy settings; the actor and value head are PPO's, so PPO's network and its VecNormalize statistics are
kept, and the Q-critic is the entry's ``qf``), with ``from_ppo``'s critic warm-up, and (c) the same without the
warm-up (``critic_warmup_updates=0``). Both evaluate 10 deterministic episodes every ``--eval-freq`` env
steps and stop at the first evaluation >= ``--threshold`` or after ``--continue-steps``; the model they stop with is
then evaluated over 100 episodes. One torch thread per process.

Models live in ``--work-dir`` (outside the clone); the small files (``result.json`` and ``evaluations.csv`` per
arm, ``report.md``) go to ``--output``. Each phase (pretraining, each continuation) writes its result when it
ends, and a rerun skips finished phases: a kill loses at most the phase it interrupted.
"""

import argparse
import csv
import datetime
import json
import pathlib
import time

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import EvalCallback, StopTrainingOnRewardThreshold
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecNormalize

from sb3_hmfp import HMFP
from sb3_hmfp.checkpoints import save_durably, write_json_atomically
from sb3_hmfp.checks import UsageError, check_distinct, check_positive
from sb3_hmfp.config import load_entry, make_envs, normalize_kwargs, to_hmfp_kwargs
from sb3_hmfp.pretrained import frozen_statistics

ENV_ID = "BipedalWalker-v3"
#: PPO going on; HMFP.from_ppo as it comes (its critic warms up first); HMFP.from_ppo without the warm-up.
ARMS = ("ppo", "hmfp", "hmfp-no-warmup")


def ppo_entry() -> dict:
    """rl-zoo's shipped PPO entry for the walker, as rl-zoo reads it."""
    import rl_zoo3
    import yaml

    path = pathlib.Path(rl_zoo3.__file__).parent / "hyperparams" / "ppo.yml"
    return dict(yaml.safe_load(path.read_text())[ENV_ID])


def training_env(n_envs: int, seed: int, stats: pathlib.Path) -> VecNormalize:
    """``n_envs`` walkers in the pretrained PPO's VecNormalize statistics, which go on updating."""
    return VecNormalize.load(str(stats), make_envs(ENV_ID, n_envs, seed, None, training=True))


def continue_training(model, arm: str, seed: int, args: argparse.Namespace, out: pathlib.Path, work: pathlib.Path) -> dict:
    """Train ``model`` until the threshold or ``args.continue_steps``; return the arm's result."""
    eval_env = make_envs(ENV_ID, 1, 10_000 + seed, {}, training=False)  # statistics synced from training
    stop = StopTrainingOnRewardThreshold(reward_threshold=args.threshold, verbose=0)
    evaluator = EvalCallback(
        eval_env,
        callback_on_new_best=stop,
        log_path=str(work),  # EvalCallback keeps its history only when it has a log path
        n_eval_episodes=10,
        eval_freq=max(args.eval_freq // model.n_envs, 1),
        deterministic=True,
        verbose=0,
    )
    start_steps = model.num_timesteps
    started = time.monotonic()
    model.learn(args.continue_steps, callback=evaluator, reset_num_timesteps=False)
    minutes = (time.monotonic() - started) / 60
    steps = [int(t) - start_steps for t in evaluator.evaluations_timesteps]
    means = [float(np.mean(r)) for r in evaluator.evaluations_results]
    with open(out / "evaluations.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["steps_after_checkpoint", "timesteps", "mean_return"])
        writer.writerows(zip(steps, evaluator.evaluations_timesteps, means))
    reached = next((s for s, m in zip(steps, means) if m >= args.threshold), None)
    mean, std = evaluate_policy(model, evaluator.eval_env, n_eval_episodes=100, deterministic=True)
    return {
        "arm": arm,
        "seed": seed,
        "steps_to_threshold": reached,
        "steps_trained": model.num_timesteps - start_steps,
        "minutes": round(minutes, 2),
        "final_100_episodes": [round(float(mean), 1), round(float(std), 1)],
        "best_10_episodes": round(max(means), 1) if means else None,
    }


def run_seed(seed: int, args: argparse.Namespace) -> list[dict]:
    th.set_num_threads(1)
    work = args.work_dir / f"seed{seed}"
    work.mkdir(parents=True, exist_ok=True)
    out = args.output / f"seed{seed}"
    out.mkdir(parents=True, exist_ok=True)
    entry = ppo_entry()
    ppo_kwargs = {k: v for k, v in entry.items() if k not in ("normalize", "n_envs", "n_timesteps", "policy")}
    ppo_normalize = normalize_kwargs(entry)
    checkpoint, stats = work / "ppo_pretrained.zip", work / "ppo_pretrained_vecnormalize.pkl"

    if not (out / "pretrain.json").exists():
        set_random_seed(seed)
        env = make_envs(ENV_ID, entry["n_envs"], seed, ppo_normalize, training=True)
        model = PPO("MlpPolicy", env, seed=seed, **ppo_kwargs)
        started = time.monotonic()
        model.learn(args.pretrain_steps)
        save_durably(lambda path: model.get_vec_normalize_env().save(str(path)), stats)
        save_durably(model.save, checkpoint)  # last: the phase is done when pretrain.json is written, after it
        eval_env = frozen_statistics(stats, make_envs(ENV_ID, 1, 20_000 + seed, None, training=False))
        mean, std = evaluate_policy(model, eval_env, n_eval_episodes=100, deterministic=True)
        write_json_atomically(
            out / "pretrain.json",
            {
                "seed": seed,
                "timesteps": model.num_timesteps,
                "minutes": round((time.monotonic() - started) / 60, 2),
                "return_100_episodes": [round(float(mean), 1), round(float(std), 1)],
            },
        )
        print(f"seed {seed}: PPO pretrained {model.num_timesteps} steps, {mean:.1f} ± {std:.1f}", flush=True)

    results = []
    for arm in args.arms:
        arm_out = out / arm
        arm_out.mkdir(exist_ok=True)
        if (arm_out / "result.json").exists():
            results.append(json.loads((arm_out / "result.json").read_text()))
            continue
        set_random_seed(seed + 1)
        if arm == "ppo":
            model = PPO.load(str(checkpoint), env=training_env(entry["n_envs"], seed + 1, stats))
            model.set_random_seed(seed + 1)
        else:
            hmfp_entry = load_entry(ENV_ID)
            kwargs = to_hmfp_kwargs(hmfp_entry)
            # PPO's network (and so its ``log_std``); the entry's Q-critic beside it.
            kwargs["policy_kwargs"] = {
                "net_arch": {"pi": [64, 64], "vf": [64, 64], "qf": kwargs["policy_kwargs"]["net_arch"]["qf"]}
            }
            env = training_env(hmfp_entry["n_envs"], seed + 1, stats)
            if arm == "hmfp-no-warmup":
                kwargs["critic_warmup_updates"] = 0  # the DPG step from the first off-policy update on
            model = HMFP.from_ppo(str(checkpoint), env=env, seed=seed + 1, **kwargs)
        result = continue_training(model, arm, seed, args, arm_out, work / arm)
        write_json_atomically(arm_out / "result.json", result)
        print(f"seed {seed} {arm}: {result}", flush=True)
        results.append(result)
    return results


def write_report(args: argparse.Namespace) -> None:
    rows = []
    for folder in sorted(args.output.glob("seed*")):
        pretrain = json.loads((folder / "pretrain.json").read_text()) if (folder / "pretrain.json").exists() else None
        for arm in ARMS:
            path = folder / arm / "result.json"
            if pretrain and path.exists():
                rows.append((pretrain, json.loads(path.read_text())))
    lines = [
        f"# {ENV_ID}: from a PPO checkpoint, PPO going on against HMFP.from_ppo",
        "",
        f"PPO (rl-zoo's config) pretrained {args.pretrain_steps:,} steps; each arm then trains until its first "
        f"10-episode evaluation >= {args.threshold:g} (every {args.eval_freq:,} steps) or {args.continue_steps:,} "
        f"more steps. Command: `python benchmarks/from_ppo_walker.py --seeds {' '.join(map(str, args.seeds))} "
        f"--pretrain-steps {args.pretrain_steps} --continue-steps {args.continue_steps} --work-dir <models>` "
        f"(report written {datetime.date.today()}). Arms: `ppo` goes on with rl-zoo's config; `hmfp` is "
        "`HMFP.from_ppo` with the shipped walker entry's hyperparameters and from_ppo's critic warm-up; "
        "`hmfp-no-warmup` the same with `critic_warmup_updates=0`. Steps count from the checkpoint. Minutes: "
        "the arm's own training wall-clock (evaluations included), two processes side by side on the 2-core "
        "machine: compare within this table only.",
        "",
        "| seed | PPO checkpoint (100 ep.) | arm | steps to threshold | minutes | 100-episode return at stop |",
        "|---|---|---|---|---|---|",
    ]
    for pretrain, result in rows:
        reached = (
            f"{result['steps_to_threshold']:,}"
            if result["steps_to_threshold"] is not None
            else (f"not within {result['steps_trained']:,}")
        )
        mean, std = result["final_100_episodes"]
        pmean, pstd = pretrain["return_100_episodes"]
        lines.append(
            f"| {result['seed']} | {pmean} ± {pstd} | {result['arm']} | {reached} | {result['minutes']} | {mean} ± {std} |"
        )
    (args.output / "report.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--pretrain-steps", type=int, default=2_000_000)
    parser.add_argument("--continue-steps", type=int, default=1_000_000)
    parser.add_argument("--eval-freq", type=int, default=25_000)
    parser.add_argument("--threshold", type=float, default=300.0)
    parser.add_argument("--work-dir", type=pathlib.Path, required=True, help="models, outside the clone")
    parser.add_argument("--output", type=pathlib.Path, default=pathlib.Path("benchmarks/results/BipedalWalker-v3-from-ppo"))
    parser.add_argument("--arms", nargs="+", choices=ARMS, default=list(ARMS), help="which continuations to run")
    parser.add_argument("--report-only", action="store_true", help="write report.md from the results so far")
    args = parser.parse_args(argv)
    try:
        for name in ("pretrain_steps", "continue_steps", "eval_freq"):
            check_positive(f"--{name.replace('_', '-')}", getattr(args, name))
        check_distinct("--seeds", args.seeds)
        check_distinct("--arms", args.arms)
    except UsageError as error:
        parser.exit(2, f"{parser.prog}: error: {error}\n")
    args.output.mkdir(parents=True, exist_ok=True)
    if not args.report_only:
        for seed in args.seeds:
            run_seed(seed, args)
    write_report(args)


if __name__ == "__main__":
    main()
