"""
Tune HMFP with Optuna, from Python and with the equivalent rl-zoo command line.

    python examples/optuna_sweep.py          # the Python sweep below
    python examples/optuna_sweep.py --cli    # and then the same sweep through rl-zoo's command line

Both sample with the project's search space, ``sb3_hmfp.zoo.sampler.sample_hmfp_params`` (the PPO part
and the off-policy part), start from the ``Pendulum-v1`` entry of ``hyperparams/hmfp.yml`` (as
rl-zoo does: sampled values override it), evaluate each trial ``N_EVALUATIONS`` times and let a median
pruner stop poor trials early. The command line (see docs/guide/tuning.md) is::

    python -m sb3_hmfp.train --algo hmfp --env Pendulum-v1 -n 20000 -optimize --n-trials 20 \\
        --n-evaluations 2 --eval-episodes 10 --sampler tpe --pruner median --seed 0 -f runs/examples/optuna/zoo

It keeps its study in ``<-f>/optuna/hmfp_Pendulum-v1.log`` (running it again continues the study) and
writes a report to ``<-f>/hmfp/report_*.csv``. Budget: ``HMFP_EXAMPLE_TIMESTEPS`` per trial (default
20,000), ``HMFP_EXAMPLE_TRIALS`` (default 20), ``HMFP_EXAMPLE_EPISODES`` per evaluation (default 10);
output in ``$HMFP_EXAMPLE_OUTPUT/optuna`` (default ``runs/examples/optuna``).
"""

import argparse
import os
import pathlib
import subprocess
import sys

import optuna
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_hmfp import HMFP
from sb3_hmfp.config import load_entry, to_hmfp_kwargs
from sb3_hmfp.zoo.sampler import sample_hmfp_params

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
TRIALS = int(os.environ.get("HMFP_EXAMPLE_TRIALS", 20))
EPISODES = int(os.environ.get("HMFP_EXAMPLE_EPISODES", 10))
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / "optuna"
N_EVALUATIONS = 2


def objective(trial: optuna.Trial) -> float:
    entry = load_entry("Pendulum-v1")
    kwargs = {**to_hmfp_kwargs(entry), **sample_hmfp_params(trial, n_actions=1, n_envs=entry["n_envs"], additional_args={})}
    model = HMFP(entry["policy"], make_vec_env("Pendulum-v1", n_envs=entry["n_envs"]), **kwargs)
    eval_env = make_vec_env("Pendulum-v1", n_envs=1, seed=1000 + trial.number)
    for evaluation in range(N_EVALUATIONS):
        model.learn(TIMESTEPS // N_EVALUATIONS, reset_num_timesteps=evaluation == 0)
        mean_reward, _ = evaluate_policy(model, eval_env, n_eval_episodes=EPISODES, deterministic=True)
        trial.report(mean_reward, step=model.num_timesteps)
        if trial.should_prune():
            raise optuna.TrialPruned()
    return mean_reward


def cli_command(log_folder: pathlib.Path) -> list[str]:
    """The same sweep as rl-zoo's ``train -optimize`` (with HMFP registered), as an argument list."""
    return [
        sys.executable, "-m", "sb3_hmfp.train", "--algo", "hmfp", "--env", "Pendulum-v1", "-n", str(TIMESTEPS),
        "-optimize", "--n-trials", str(TRIALS), "--n-evaluations", str(N_EVALUATIONS), "--eval-episodes", str(EPISODES),
        "--sampler", "tpe", "--pruner", "median", "--seed", "0", "-f", str(log_folder),
    ]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cli", action="store_true", help="also run the sweep with the rl-zoo command line")
    args = parser.parse_args()

    study = optuna.create_study(
        direction="maximize", sampler=optuna.samplers.TPESampler(seed=0), pruner=optuna.pruners.MedianPruner()
    )
    study.optimize(objective, n_trials=TRIALS, catch=(ValueError,))  # a diverging config (NaN) fails its trial only
    print(f"Python sweep: best mean reward {study.best_value:.1f} with {study.best_params}")
    OUTPUT.mkdir(parents=True, exist_ok=True)
    study.trials_dataframe().to_csv(OUTPUT / "python_sweep.csv")

    if args.cli:
        command = cli_command(OUTPUT / "zoo")
        print("Running:", " ".join(command[1:]))
        subprocess.run(command, check=True)
        journal = OUTPUT / "zoo" / "optuna" / "hmfp_Pendulum-v1.log"
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
        zoo_study = optuna.load_study(study_name="hmfp_Pendulum-v1", storage=storage)
        print(f"CLI sweep: {len(zoo_study.trials)} trials in {journal}, best mean reward {zoo_study.best_value:.1f}")


if __name__ == "__main__":
    main()
