"""
The one way every entry point builds a run's model and envs from an rl-zoo style config: :class:`ZooExperiment`,
rl-zoo's ``ExperimentManager`` with HMFP known and three of its traps closed. ``python -m sb3_hmfp.train`` runs
rl-zoo's own ``train`` over it; :class:`sb3_hmfp.run.Run` (the main job, the benchmark and its workers) builds one
per run with :func:`experiment_manager`.
"""

import argparse
import os
import pathlib
import tempfile
from typing import Any

import yaml
from rl_zoo3.exp_manager import ExperimentManager
from stable_baselines3.common.vec_env import VecEnv

from sb3_hmfp.zoo.registration import preprocess_hmfp_schedules, register


class ZooExperiment(ExperimentManager):
    """
    rl-zoo's ``ExperimentManager`` (same arguments), with HMFP registered (its own learning rates take rl-zoo's
    ``lin_<x>`` schedules) and:

    - evaluation envs take the entry's ``env_kwargs`` unless the command line gives their own (rl-zoo gives them
      the command line's ``env_kwargs`` only), so that a run, or a sweep's trial, is evaluated on the env it trains on;
    - a new run's ``VecNormalize`` statistics start fresh (without a trained agent, rl-zoo loads
      ``<env>/vecnormalize.pkl`` relative to the working directory, which may hold another run's);
    - a yml config without an entry for the env trains with the entry of its newest earlier version, unchanged, and
      says so (rl-zoo names its MuJoCo entries for the v4 envs: ``HalfCheetah-v4``'s for ``HalfCheetah-v5``).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        register()
        super().__init__(*args, **kwargs)

    @staticmethod
    def _preprocess_schedules(hyperparams: dict[str, Any]) -> dict[str, Any]:
        return preprocess_hmfp_schedules(ExperimentManager._preprocess_schedules(hyperparams))

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        from sb3_hmfp.checks import read_yml
        from sb3_hmfp.zoo.cli import config_entry_name

        env_id = self.env_name.gym_id
        entries = read_yml(self.config) if self.config.endswith((".yml", ".yaml")) else {}
        name = config_entry_name(entries, env_id, earlier_version=True)
        if name in (None, env_id, "default"):
            return super().read_hyperparameters()
        print(f"{self.config} has no {env_id} entry: {self.algo} trains with its {name} entry, unchanged")
        config = self.config
        with tempfile.TemporaryDirectory() as folder:
            # The earlier version's entry under this env's name, which is the one rl-zoo looks up.
            self.config = os.path.join(folder, "config.yml")
            pathlib.Path(self.config).write_text(yaml.safe_dump({env_id: entries[name]}))
            try:
                return super().read_hyperparameters()
            finally:
                self.config = config

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]):
        processed = super()._preprocess_hyperparams(hyperparams)  # sets env_kwargs to the entry's, if it has them
        if not self.eval_env_kwargs:  # none on the command line (nor the command line's env_kwargs)
            self.eval_env_kwargs = self.env_kwargs
        return processed

    def _maybe_normalize(self, env: VecEnv, eval_env: bool) -> VecEnv:
        if self.continue_training:
            return super()._maybe_normalize(env, eval_env)
        # rl-zoo looks for <dirname(trained_agent)>/<env>/vecnormalize.pkl: for a new run, inside a folder that does
        # not exist, where it finds nothing.
        trained_agent, self.trained_agent = self.trained_agent, os.path.join(os.devnull, "new-run.zip")
        try:
            return super()._maybe_normalize(env, eval_env)
        finally:
            self.trained_agent = trained_agent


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
) -> ZooExperiment:
    """
    The :class:`ZooExperiment` of one run of :class:`sb3_hmfp.run.Run`: it reads the config entry (schedules,
    ``policy_kwargs``, ``normalize``, wrappers, callbacks, ``env_kwargs``, ``frame_stack``), builds the training envs
    (``setup_experiment``) and evaluation envs (``create_envs``), and the model (:func:`setup`). Its own evaluation
    and checkpoint callbacks are off: the run attaches its own, and the entry's (``callbacks``).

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
    return ZooExperiment(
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


def setup(experiment: ZooExperiment):
    """``experiment.setup_experiment()``'s model on its training envs, the entry read."""
    model, _ = experiment.setup_experiment()
    return model
