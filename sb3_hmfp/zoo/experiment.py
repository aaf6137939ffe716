"""The one way a run builds its model and envs from an rl-zoo style config: rl-zoo's ``ExperimentManager``."""

import argparse
import pathlib


def experiment_manager(
    args: argparse.Namespace,
    algo: str,
    env_id: str,
    log_folder: str | pathlib.Path,
    n_timesteps: int,
    seed: int,
    config: str | pathlib.Path | None = None,
    trained_agent: str = "",
    tensorboard_log: str = "",
    verbose: int = 0,
    device: str = "auto",
):
    """
    rl-zoo's ``ExperimentManager`` for one run, with HMFP registered, as ``python -m sb3_hmfp.train`` builds it:
    it reads the config entry (schedules, ``policy_kwargs``, ``normalize``, wrappers, callbacks, ``env_kwargs``,
    ``frame_stack``), builds the training envs (``setup_experiment``) and evaluation envs (``create_envs``), and
    the model (:func:`setup`). Its own evaluation and checkpoint callbacks are off: each entry point attaches its
    own, and the entry's (``callbacks``).

    :param args: the run's arguments, which rl-zoo writes to ``args.yml`` in its log folder
    :param algo: rl-zoo algorithm name (``hmfp``, ``ppo``, ...)
    :param env_id: Gymnasium id
    :param log_folder: rl-zoo's log folder (monitor files, ``config.yml``, ``args.yml``)
    :param n_timesteps: the run's training budget (overrides the entry's)
    :param seed: seed of the envs and the model
    :param config: the yml file of the entry (None: rl-zoo's own config of ``algo``)
    :param trained_agent: a model to continue (its folder holds ``replay_buffer.pkl`` and
        ``<env>/vecnormalize.pkl``); empty: a new model
    :param tensorboard_log: TensorBoard folder (empty: none)
    :param verbose: verbosity of the model (and of rl-zoo's messages)
    :param device: torch device of the model
    """
    from rl_zoo3.exp_manager import ExperimentManager

    from sb3_hmfp.zoo import register

    register()
    experiment = ExperimentManager(
        args,
        algo,
        env_id,
        str(log_folder),
        tensorboard_log=tensorboard_log,
        n_timesteps=n_timesteps,
        eval_freq=-1,
        save_freq=-1,
        trained_agent=trained_agent,
        seed=seed,
        verbose=verbose,
        device=device,
        config=None if config is None else str(config),
        log_interval=-1,
    )
    if not trained_agent:
        # rl-zoo loads a new run's VecNormalize statistics from <dirname(trained_agent)>/<env>/vecnormalize.pkl when that
        # file exists: for an empty trained_agent, a path relative to the working directory, which may hold another
        # run's. Point it inside the run's own log folder, where rl-zoo writes no such file.
        experiment.trained_agent = str(pathlib.Path(log_folder) / "new-run.zip")
    return experiment


def setup(experiment):
    """
    ``experiment.setup_experiment()``: the model on its training envs, the entry read. The evaluation envs that
    ``create_envs(eval_env=True)`` builds then take the entry's ``env_kwargs`` too (rl-zoo gives them only the
    command line's), so that a run is evaluated on the env it trains on.

    :return: the model
    """
    model, _ = experiment.setup_experiment()
    if not experiment.eval_env_kwargs:
        experiment.eval_env_kwargs = experiment.env_kwargs
    return model
