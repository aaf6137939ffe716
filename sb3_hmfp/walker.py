"""
The main job: train HMFP on BipedalWalker-v3 with a progress bar, evaluate it, save it.

    python -m sb3_hmfp.walker --n-timesteps 500000 --output runs/BipedalWalker-v3

Writes ``<output>/<name>.zip`` (the model; ``<name>`` is ``hmfp_<env>`` unless ``--name`` says otherwise),
``<output>/vecnormalize.pkl`` (observation statistics), ``<output>/checkpoints/`` (model, replay buffer and
statistics every ``--save-freq`` steps; ``--resume`` continues from the newest complete one), ``<output>/eval/``
(``EvalCallback``'s ``evaluations.npz``), ``<output>/best/`` (the best-evaluated model with its statistics),
TensorBoard logs in ``<output>/tb``, rl-zoo's log folder ``<output>/zoo`` (monitor files, the entry as read, and
the last model in rl-zoo's layout, which ``python -m sb3_hmfp.enjoy --algo hmfp --env <env> -f <output>`` plays)
and the run's ``result.json``, ``curve.csv`` and ``episodes.csv``. This module reads the command line;
:func:`sb3_hmfp.run.train_main_job` runs the job, a :class:`sb3_hmfp.run.Run` as each of the benchmark's is: its
model and envs built from the config entry by the ``ExperimentManager`` that ``train`` uses too
(:class:`sb3_hmfp.zoo.experiment.ZooExperiment`), evaluated and checkpointed by SB3's callbacks.
"""

import argparse
import pathlib

import numpy as np

from sb3_hmfp.checks import UsageError, check_env, check_positive
from sb3_hmfp.config import DEFAULT_HYPERPARAMS, load_entry
from sb3_hmfp.run import RunSpec, prepare_output, train_main_job


def model_name(env_id: str) -> str:
    """The main job's default model file name (without ``.zip``) for ``env_id``: ``hmfp_<env_id>``."""
    return f"hmfp_{env_id}"


def train_walker(
    output: str | pathlib.Path,
    env_id: str = "BipedalWalker-v3",
    n_timesteps: int | None = None,
    seed: int = 0,
    hyperparams: str | pathlib.Path = DEFAULT_HYPERPARAMS,
    eval_freq: int = 25_000,
    eval_episodes: int = 10,
    final_eval_episodes: int = 100,
    eval_envs: int = 10,
    save_freq: int = 50_000,
    resume: bool = False,
    progress_bar: bool = True,
    verbose: int = 0,
    name: str | None = None,
    keep_checkpoints: int = 3,
    overwrite: bool = False,
) -> dict:
    """
    Train HMFP with the ``env_id`` entry of ``hyperparams``, evaluate it and save it under ``output``.

    :param output: folder for the model, statistics, checkpoints, evaluations and TensorBoard logs
    :param env_id: Gymnasium id of the environment
    :param n_timesteps: training budget in env steps (None: the entry's ``n_timesteps``)
    :param seed: seed of the training and evaluation environments and of the model
    :param hyperparams: rl-zoo style yml file holding an entry for ``env_id``
    :param eval_freq: evaluate every this many env steps (summed over the training envs)
    :param eval_episodes: episodes per periodic evaluation
    :param final_eval_episodes: episodes of the final deterministic evaluation
    :param eval_envs: evaluation envs stepped together (at most as many as an evaluation has episodes), the
        policy's forward pass batched over them; SB3's ``evaluate_policy`` fixes each env's share of the episodes
        in advance, so short episodes are not favoured
    :param save_freq: checkpoint every this many env steps
    :param resume: continue from the latest checkpoint in ``output/checkpoints`` if there is one
    :param progress_bar: show a progress bar
    :param verbose: SB3 verbosity
    :param name: file name of the saved model, without ``.zip`` (None: ``hmfp_<env_id>``)
    :param keep_checkpoints: how many of the newest complete checkpoints to keep
    :param overwrite: start afresh in a folder that holds a run, deleting it (without it, and without ``resume``,
        such a folder is refused)
    :return: a summary (mean and std of the final evaluation, steps, training seconds summed over the pieces of
        a resumed run), also written to ``output/summary.json``
    """
    n_timesteps = int(load_entry(env_id, hyperparams)["n_timesteps"] if n_timesteps is None else n_timesteps)
    spec = RunSpec(
        "hmfp",
        env_id,
        seed,
        n_timesteps,
        eval_freq,
        eval_episodes,
        final_eval_episodes,
        config=str(hyperparams),
        eval_envs=eval_envs,
    )
    return train_main_job(
        spec,
        pathlib.Path(output),
        f"{name or model_name(env_id)}.zip",
        resume=resume,
        overwrite=overwrite,
        save_freq=save_freq,
        keep=keep_checkpoints,
        progress_bar=progress_bar,
        verbose=verbose,
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BipedalWalker-v3", help="Gymnasium environment id")
    parser.add_argument("-n", "--n-timesteps", type=int, default=None, help="training budget (default: the config's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default=None, help="output folder (default: runs/<env>)")
    parser.add_argument("--name", default=None, help="file name of the saved model (default: hmfp_<env>)")
    parser.add_argument("--hyperparams", default=str(DEFAULT_HYPERPARAMS), help="rl-zoo style yml config")
    parser.add_argument("--eval-freq", type=int, default=25_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--final-eval-episodes", type=int, default=100)
    parser.add_argument("--eval-envs", type=int, default=10, help="evaluation envs stepped together (faster evaluations)")
    parser.add_argument("--save-freq", type=int, default=50_000)
    parser.add_argument("--resume", action="store_true", help="continue from the newest complete checkpoint")
    parser.add_argument("--overwrite", action="store_true", help="start afresh in a folder that holds a run, deleting it")
    parser.add_argument("--keep-checkpoints", type=int, default=3, help="how many of the newest checkpoints to keep")
    parser.add_argument("--no-progress-bar", action="store_true")
    parser.add_argument("-v", "--verbose", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        check_env(args.env, [])
        for flag, value in [
            ("-n/--n-timesteps", args.n_timesteps),
            ("--eval-freq", args.eval_freq),
            ("--eval-episodes", args.eval_episodes),
            ("--final-eval-episodes", args.final_eval_episodes),
            ("--eval-envs", args.eval_envs),
            ("--save-freq", args.save_freq),
            ("--keep-checkpoints", args.keep_checkpoints),
        ]:
            check_positive(flag, value)
        load_entry(args.env, args.hyperparams)
        prepare_output(pathlib.Path(args.output or f"runs/{args.env}"), args.resume, args.overwrite)
    except KeyError as error:  # the config has no entry for the env: the message names the file and its entries
        raise SystemExit(f"error: {error.args[0]}") from None
    except UsageError as error:
        raise SystemExit(f"error: {error}") from None
    np.set_printoptions(precision=3)
    try:
        train_walker(
            args.output or f"runs/{args.env}",
            env_id=args.env,
            n_timesteps=args.n_timesteps,
            seed=args.seed,
            hyperparams=args.hyperparams,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            final_eval_episodes=args.final_eval_episodes,
            eval_envs=args.eval_envs,
            save_freq=args.save_freq,
            resume=args.resume,
            progress_bar=not args.no_progress_bar,
            verbose=args.verbose,
            name=args.name,
            keep_checkpoints=args.keep_checkpoints,
            overwrite=args.overwrite,
        )
    except UsageError as error:  # found once the run's folder is read (no checkpoint to resume from)
        raise SystemExit(f"error: {error}") from None
    except KeyboardInterrupt:
        output = args.output or f"runs/{args.env}"
        raise SystemExit(
            f"interrupted: rerun with --resume to continue {output} from its newest complete checkpoint"
        ) from None


if __name__ == "__main__":
    main()
