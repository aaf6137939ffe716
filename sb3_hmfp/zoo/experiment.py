"""
The one way every entry point builds a run's model and envs from an rl-zoo style config: :class:`ZooExperiment`,
rl-zoo's ``ExperimentManager`` with HMFP known, three of its traps closed and the run layer's checkpoints
(``sb3_hmfp.checkpoints``). ``python -m sb3_hmfp.train`` runs rl-zoo's own ``train`` over it;
:class:`sb3_hmfp.run.Run` (the main job, the benchmark and its workers) builds one per run with
:func:`experiment_manager`.
"""

import argparse
import os
import pathlib
import tempfile
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import yaml
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.utils import get_class_by_name, get_wrapper_class
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv

from sb3_hmfp.checks import UsageError
from sb3_hmfp.zoo.registration import preprocess_hmfp_schedules, register


def split_episode_wrappers(wrappers: Any) -> tuple[list, list]:
    """
    An entry's ``train_env_wrapper`` (rl-zoo's ``env_wrapper`` format: a name, a one-key dict of a name and its
    keyword arguments, or a list of them) split in order into the wrappers that go over the monitor and those that
    end episodes (``ends_episodes = True``) and so go under it.

    :param wrappers: the entry's value (None: none)
    :return: the two lists, in the entry's format
    """
    over, under = [], []
    for item in [] if wrappers is None else wrappers if isinstance(wrappers, list) else [wrappers]:
        name = next(iter(item)) if isinstance(item, dict) else item
        if isinstance(name, str):
            try:
                name = get_class_by_name(name)
            except (ImportError, AttributeError, ValueError) as error:
                raise UsageError(f"train_env_wrapper: no wrapper {name!r} ({error})") from None
        (under if getattr(name, "ends_episodes", False) else over).append(item)
    return over, under


def train_wrapped(wrapper: Callable[[gym.Env], gym.Env], env: gym.Env) -> gym.Env:
    """``wrapper(env)``, with bad keyword arguments of a ``train_env_wrapper`` refused in one line (a ``UsageError``)."""
    try:
        return wrapper(env)
    except (TypeError, ValueError) as error:
        raise UsageError(f"train_env_wrapper: {error}") from None


class ZooExperiment(ExperimentManager):
    """
    rl-zoo's ``ExperimentManager`` (same arguments), with HMFP registered (its own learning rates take rl-zoo's
    ``lin_<x>`` schedules) and:

    - evaluation envs take the entry's ``env_kwargs`` unless the command line gives their own (rl-zoo gives them
      the command line's ``env_kwargs`` only), so that a run, or a sweep's trial, is evaluated on the env it trains on;
    - an entry's ``train_env_wrapper`` (rl-zoo's ``env_wrapper`` format) wraps the training envs only: a wrapper
      that changes what the agent learns from (:mod:`sb3_hmfp.wrappers`), while every evaluation stays on the env
      itself. A wrapper that changes rewards, such as a reward shaping, goes outside the monitor and
      ``env_wrapper``, so that the monitor's returns stay the env's own; one that ends episodes (a class attribute
      ``ends_episodes = True``, such as :class:`~sb3_hmfp.wrappers.TruncateOnStall`) goes under the monitor, so
      that the monitor records the episodes it ends;
    - a new run's ``VecNormalize`` statistics start fresh (without a trained agent, rl-zoo loads
      ``<env>/vecnormalize.pkl`` relative to the working directory, which may hold another run's);
    - a yml config without an entry for the env trains with the entry of its newest earlier version, unchanged, and
      says so (rl-zoo names its MuJoCo entries for the v4 envs: ``HalfCheetah-v4``'s for ``HalfCheetah-v5``);
    - ``save_freq``'s checkpoints are the run layer's (:class:`~sb3_hmfp.callbacks.RunCheckpointCallback`, in
      rl-zoo's place and names, ``rl_model_<steps>_steps``): the model, its replay buffer and VecNormalize
      statistics, flushed to disk, then a manifest that marks the checkpoint complete, so that ``resume`` continues
      after a kill at any instant; the newest 2 are kept whole, the older ones' models only (rl-zoo keeps every
      model, for ``enjoy --load-checkpoint``).

    :param resume: continue a run from one of its complete checkpoints (the run's folder, the checkpoint's step
        count), as :func:`sb3_hmfp.zoo.cli.train_resume_point` finds it: the run keeps its folder (monitor files and
        ``evaluations.npz`` go on, the older entries kept), refuses a config other than the one it was trained with,
        and trains what is left of its budget, its step count going on from the checkpoint's (None: a new run, or
        rl-zoo's ``trained_agent``)
    """

    def __init__(self, *args: Any, resume: tuple[pathlib.Path, int] | None = None, **kwargs: Any) -> None:
        register()
        super().__init__(*args, **kwargs)
        self.train_env_wrapper: Callable[[gym.Env], gym.Env] | None = None
        self.train_env_episode_wrapper: Callable[[gym.Env], gym.Env] | None = None
        self.resume = resume
        if resume is not None:
            self.save_path = str(resume[0])
            self.params_path = f"{self.save_path}/{self.env_name}"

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
            return self._check_resumed_config(*super().read_hyperparameters())
        print(f"{self.config} has no {env_id} entry: {self.algo} trains with its {name} entry, unchanged")
        config = self.config
        with tempfile.TemporaryDirectory() as folder:
            # The earlier version's entry under this env's name, which is the one rl-zoo looks up.
            self.config = os.path.join(folder, "config.yml")
            pathlib.Path(self.config).write_text(yaml.safe_dump({env_id: entries[name]}))
            try:
                return self._check_resumed_config(*super().read_hyperparameters())
            finally:
                self.config = config

    def _check_resumed_config(self, hyperparams: dict[str, Any], saved: dict[str, Any]) -> tuple[dict, dict]:
        """Refuse to resume a run with another config than the one its ``config.yml`` records (it would mix two)."""
        from sb3_hmfp.checks import changed_keys

        path = pathlib.Path(self.params_path, "config.yml")
        if self.resume is None or not path.exists():
            return hyperparams, saved
        trained_with = dict(yaml.load(path.read_text(), Loader=yaml.UnsafeLoader))
        current = dict(saved)
        if trained_with != current:
            changed = changed_keys(trained_with, current)
            raise UsageError(
                f"{self.save_path} was trained with another config (changed: {', '.join(changed)}): resume it with "
                "the config and -params it was started with"
            )
        return hyperparams, saved

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]):
        over, under = split_episode_wrappers(hyperparams.pop("train_env_wrapper", None))
        self.train_env_wrapper = get_wrapper_class({"train_env_wrapper": over or None}, "train_env_wrapper")
        self.train_env_episode_wrapper = get_wrapper_class({"train_env_wrapper": under or None}, "train_env_wrapper")
        processed = super()._preprocess_hyperparams(hyperparams)  # sets env_kwargs to the entry's, if it has them
        if not self.eval_env_kwargs:  # none on the command line (nor the command line's env_kwargs)
            self.eval_env_kwargs = self.env_kwargs
        if self.resume is not None:  # the monitor files go on (SB3's Monitor would start them afresh)
            self.monitor_kwargs = {**self.monitor_kwargs, "override_existing": False}
        return processed

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        """
        rl-zoo's; training envs (not ``eval_env``) get the entry's ``train_env_wrapper``: its episode wrappers under
        the monitor, the others on top of ``env_wrapper``.
        """
        if eval_env or (self.train_env_wrapper is None and self.train_env_episode_wrapper is None):
            return super().create_envs(n_envs, eval_env, no_log)
        env_wrapper, over, under = self.env_wrapper, self.train_env_wrapper, self.train_env_episode_wrapper

        def wrap(monitor: gym.Env) -> gym.Env:
            assert isinstance(monitor, Monitor), "rl-zoo wraps the monitor with env_wrapper"
            if under is not None:
                monitor.env = train_wrapped(under, monitor.env)  # between the env and its monitor, not stepped yet
            env = monitor if env_wrapper is None else env_wrapper(monitor)
            return env if over is None else train_wrapped(over, env)

        self.env_wrapper = wrap
        try:
            return super().create_envs(n_envs, eval_env, no_log)
        finally:
            self.env_wrapper = env_wrapper

    def create_callbacks(self) -> None:
        """
        rl-zoo's callbacks, its ``CheckpointCallback`` replaced by the run layer's (in its place and names) and moved
        after the evaluation: a step that both evaluate and checkpoint is checkpointed with its evaluation recorded,
        so that a kill between the two makes the evaluation again on resume rather than lose it.
        """
        from sb3_hmfp.callbacks import RunCheckpointCallback

        super().create_callbacks()
        for callback in [c for c in self.callbacks if type(c) is CheckpointCallback]:
            # rl-zoo keeps every checkpoint's model: so does this one, the replay buffers of the newest 2 only.
            checkpoint = RunCheckpointCallback(
                callback.save_freq, callback.save_path, keep=2, name_prefix="rl_model", keep_models=True
            )
            checkpoint.verbose = callback.verbose
            self.callbacks.remove(callback)
            self.callbacks.append(checkpoint)

    def setup_experiment(self) -> tuple[BaseAlgorithm, dict[str, Any]] | None:
        """rl-zoo's, and for a resumed run its checkpoint loaded and its evaluation history restored."""
        from sb3_hmfp.callbacks import restore_evaluations
        from sb3_hmfp.checkpoints import load_checkpoint

        result = super().setup_experiment()
        if self.resume is None or result is None:
            return result
        model, saved_hyperparams = result
        folder, steps = self.resume
        model = load_checkpoint(model, folder, steps, "rl_model")
        for callback in self.callbacks:
            if isinstance(callback, EvalCallback):
                restore_evaluations(callback, steps)
        print(f"Resuming from {folder}/rl_model_{steps}_steps.zip ({steps} steps of {self.n_timesteps})", flush=True)
        return model, saved_hyperparams

    def learn(self, model: BaseAlgorithm) -> None:
        """rl-zoo's; a resumed run trains what is left of its budget, its step count going on from the checkpoint's."""
        if self.resume is None:
            return super().learn(model)
        # rl-zoo's log_interval: -1 SB3's default, below -1 none.
        kwargs = {} if self.log_interval == -1 else {"log_interval": self.log_interval if self.log_interval > -1 else None}
        try:
            model.learn(self.n_timesteps - model.num_timesteps, callback=self.callbacks, reset_num_timesteps=False, **kwargs)
        except KeyboardInterrupt:  # as rl-zoo: the model so far is saved
            pass
        finally:
            if self.callbacks:
                self.callbacks[0].on_training_end()
            model.env.close()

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
