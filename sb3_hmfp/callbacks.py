"""Callbacks for HMFP and its peers: the paper's per-episode curves, and a resumable run's evaluations and checkpoints."""

import json
import pathlib
import shutil
import time
from collections.abc import Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

from sb3_hmfp.checkpoints import checkpoint_files, complete_checkpoints, fsync_path, replace_folder, write_json_atomically

#: BipedalWalker's observation[2] is 0.3 * hull_velocity_x * (VIEWPORT_W / SCALE) / FPS = 0.12 * v_x,
#: with v_x the hull's horizontal velocity in Box2D world units (metres) per second.
WALKER_VELOCITY = (2, 0.3 * (600 / 30.0) / 50)

#: The logged key that stands for the critic loss, per algorithm family (PPO has no Q-critic: its value loss).
CRITIC_LOSS_KEYS = ("train/critic_loss", "train/value_loss")


class EpisodeMetricsCallback(BaseCallback):
    """
    Record, for every finished training episode, the paper's curves: episode reward, the average
    reward of the last 100 episodes, the critic loss (the last logged ``train/critic_loss``; for
    algorithms without a Q-critic, ``train/value_loss``, labelled as such), and the mean and maximum
    hull velocity over the episode (from the raw observation).

    :param velocity: (index, scale) such that ``raw_obs[index] / scale`` is the forward velocity in m/s;
        None when the env has no such component
    :param verbose: verbosity
    """

    def __init__(self, velocity: tuple[int, float] | None = None, verbose: int = 0):
        super().__init__(verbose)
        self.velocity = velocity
        self.episodes: list[dict] = []
        self._loss: tuple[str, float] | None = None
        self._velocity_sums: np.ndarray | None = None
        self._velocity_max: np.ndarray | None = None
        self._steps: np.ndarray | None = None

    def _on_training_start(self) -> None:
        n_envs = self.training_env.num_envs
        self._velocity_sums, self._velocity_max, self._steps = np.zeros(n_envs), np.full(n_envs, -np.inf), np.zeros(n_envs)

    def _raw_observations(self) -> np.ndarray:
        vec_normalize = self.model.get_vec_normalize_env()
        return vec_normalize.get_original_obs() if vec_normalize is not None else self.locals["new_obs"]

    def _on_step(self) -> bool:
        for key in CRITIC_LOSS_KEYS:
            if key in self.model.logger.name_to_value:
                self._loss = (key, float(self.model.logger.name_to_value[key]))
                break
        dones, infos = self.locals["dones"], self.locals["infos"]
        if self.velocity is not None:
            index, scale = self.velocity
            observations = self._raw_observations().copy()
            for i, done in enumerate(dones):
                if done and infos[i].get("terminal_observation") is not None:
                    terminal = infos[i]["terminal_observation"]
                    vec_normalize = self.model.get_vec_normalize_env()
                    observations[i] = vec_normalize.unnormalize_obs(terminal) if vec_normalize is not None else terminal
            speed = observations[:, index] / scale
            self._velocity_sums += speed
            self._velocity_max = np.maximum(self._velocity_max, speed)
        self._steps += 1
        for i, done in enumerate(dones):
            if not done or "episode" not in infos[i]:
                continue
            reward = float(infos[i]["episode"]["r"])
            recent = [episode["reward"] for episode in self.episodes[-99:]] + [reward]
            record = {
                "episode": len(self.episodes) + 1,
                "timesteps": int(self.num_timesteps),
                "reward": reward,
                "length": int(infos[i]["episode"]["l"]),
                "avg100_reward": float(np.mean(recent)),
                "critic_loss": None if self._loss is None else self._loss[1],
                "critic_loss_key": None if self._loss is None else self._loss[0],
                "mean_velocity": None,
                "max_velocity": None,
            }
            if self.velocity is not None:
                record["mean_velocity"] = float(self._velocity_sums[i] / max(self._steps[i], 1))
                record["max_velocity"] = float(self._velocity_max[i])
            self.episodes.append(record)
            self._velocity_sums[i], self._velocity_max[i], self._steps[i] = 0.0, -np.inf, 0
        return True


class RunCheckpointCallback(CheckpointCallback):
    """
    SB3's ``CheckpointCallback`` (model, replay buffer, VecNormalize statistics) plus what a resumed run needs to
    lose nothing: a manifest ``<prefix>_<steps>_steps.json``, written last and atomically once the checkpoint's
    files are flushed to disk, which marks the checkpoint complete, names its files and holds the run's state; and
    retention of the newest ``keep`` complete checkpoints (older ones are deleted, or all but their models). The protocol is
    ``sb3_hmfp.checkpoints``'.

    :param save_freq: checkpoint every this many calls (env steps of one env); 0: only when :meth:`save` is called
    :param save_path: folder of the checkpoints
    :param state: what the manifest holds besides the step count and the files (the run's training time, its
        evaluations...), asked for at each save
    :param keep: how many complete checkpoints to keep (>= 1)
    :param name_prefix: file-name prefix, as for ``CheckpointCallback``
    :param keep_models: of an older checkpoint, keep the model (as SB3's ``CheckpointCallback`` keeps every one),
        deleting the rest (replay buffer, statistics, manifest: no longer a checkpoint to resume from)
    """

    def __init__(
        self,
        save_freq: int,
        save_path: str,
        state: Callable[[], dict] | None = None,
        keep: int = 3,
        name_prefix: str = "hmfp",
        keep_models: bool = False,
    ):
        super().__init__(
            max(save_freq, 1), save_path, name_prefix=name_prefix, save_replay_buffer=True, save_vecnormalize=True
        )
        self.periodic = save_freq > 0
        self.saved_at: int | None = None  # the step count of the last checkpoint this callback saved
        self.state = state
        self.keep, self.keep_models = keep, keep_models

    def _on_step(self) -> bool:
        # A step already checkpointed (after its evaluation) is not saved a second time.
        if self.periodic and self.n_calls % self.save_freq == 0 and self.saved_at != self.model.num_timesteps:
            self.save()
        return True

    def save(self) -> None:
        """Checkpoint now: SB3's files, flushed to disk, then the manifest, then the oldest checkpoints dropped."""
        self.num_timesteps = self.model.num_timesteps  # also when called by another callback, before this one's step
        save_freq, self.save_freq = self.save_freq, 1  # CheckpointCallback saves when n_calls % save_freq == 0
        try:
            super()._on_step()
        finally:
            self.save_freq = save_freq
        folder = pathlib.Path(self.save_path)
        files = [path for path in checkpoint_files(folder, self.name_prefix, int(self.num_timesteps))[:3] if path.exists()]
        for path in files:  # no replay buffer for on-policy algorithms, no statistics without VecNormalize
            fsync_path(path)
        # The run's state, then this checkpoint's own step count and files (a state read back from an earlier
        # manifest holds that one's).
        manifest = dict(self.state() if self.state else {}, timesteps=int(self.num_timesteps), files=[p.name for p in files])
        write_json_atomically(pathlib.Path(self._checkpoint_path(extension="json")), manifest)
        self.saved_at = int(self.num_timesteps)
        for steps in complete_checkpoints(folder, self.name_prefix)[self.keep :]:
            # The manifest first: a kill midway leaves an unmarked (incomplete) checkpoint, never a marked one
            # whose files are gone.
            model, *others = checkpoint_files(folder, self.name_prefix, steps)
            for path in reversed(others if self.keep_models else [model, *others]):
                path.unlink(missing_ok=True)


def restore_evaluations(callback: EvalCallback, steps: int) -> None:
    """
    Give ``callback``, on resume from the checkpoint at ``steps``, the evaluation history up to it from its
    ``evaluations.npz`` (those after it are of work being redone, and SB3 would otherwise overwrite the file with
    the new evaluations only) and the best mean return recorded, so that its best model is replaced only by a better
    one.
    """
    if callback.log_path is None or not pathlib.Path(callback.log_path + ".npz").exists():
        return
    with np.load(callback.log_path + ".npz") as history:
        keep = history["timesteps"] <= steps
        callback.evaluations_timesteps = history["timesteps"][keep].tolist()
        callback.evaluations_results = history["results"][keep].tolist()
        callback.evaluations_length = history["ep_lengths"][keep].tolist()
        if len(history["results"]):  # every evaluation recorded: the best model on disk may be a later one's
            callback.best_mean_reward = float(np.max(np.mean(history["results"], axis=1)))


class RunEvalCallback(EvalCallback):
    """
    SB3's ``EvalCallback`` (deterministic episodes on a separate env, the best model kept) as a resumable run uses
    it:

    - on the run's schedule: every ``eval_freq`` env steps summed over the training envs, and, with
      ``eval_seconds``, every that many seconds of training, so that runs of different speeds are evaluated at the
      same training times; once ``time_budget`` seconds of training are used up, a last evaluation ends training;
    - a training clock that stops during evaluations and what follows them (``train_seconds``), summed over the
      pieces of a resumed run;
    - the best model kept with its VecNormalize statistics and its record (``best_model.zip``,
      ``vecnormalize.pkl``, ``best.json``) in ``best_model_save_path``, a folder swapped in whole, so that a kill
      leaves the previous best or the new one, never a model beside another's statistics;
    - ``after_evaluation(callback)`` after each evaluation, with the clock stopped: the run records the evaluation
      and checkpoints (a kill between the two then makes the evaluation again, where the other order would lose it).

    :param eval_env: the evaluation envs
    :param n_eval_episodes: episodes of each evaluation
    :param eval_freq: evaluate every this many env steps, summed over the training envs
    :param best_model_save_path: folder of the best model (None: not kept)
    :param log_path: folder of ``evaluations.npz``, SB3's record of every evaluation
    :param eval_seconds: also evaluate every this many seconds of training (None: by steps only)
    :param time_budget: seconds of training after which training ends (None: no time budget)
    :param train_seconds: seconds of training of the earlier pieces of a resumed run
    :param after_evaluation: called after each evaluation with this callback; training stops if it returns False
    :param verbose: verbosity
    """

    def __init__(
        self,
        eval_env,
        n_eval_episodes: int,
        eval_freq: int,
        best_model_save_path: str | pathlib.Path | None = None,
        log_path: str | pathlib.Path = "eval",
        eval_seconds: float | None = None,
        time_budget: float | None = None,
        train_seconds: float = 0.0,
        after_evaluation: Callable[["RunEvalCallback"], bool] | None = None,
        verbose: int = 0,
    ):
        # eval_freq=1: SB3's check (every eval_freq calls) always passes; _on_step decides when to evaluate.
        super().__init__(
            eval_env, n_eval_episodes=n_eval_episodes, eval_freq=1, log_path=str(log_path),
            deterministic=True, verbose=verbose,
        )  # fmt: skip
        self.steps_between, self.eval_seconds, self.time_budget = eval_freq, eval_seconds, time_budget
        self.best_folder = None if best_model_save_path is None else pathlib.Path(best_model_save_path)
        self.after_evaluation = after_evaluation
        self.seconds_before, self.segment_start = train_seconds, None
        self.next_eval = self.next_eval_seconds = None
        self.last_std = None

    def train_seconds(self) -> float:
        """Seconds of training so far, evaluations left out, summed over the pieces of a resumed run."""
        running = 0.0 if self.segment_start is None else time.monotonic() - self.segment_start
        return self.seconds_before + running

    def out_of_time(self) -> bool:
        """Whether the time budget is used up (never, without one)."""
        return self.time_budget is not None and self.train_seconds() >= self.time_budget

    def restore(self, steps: int) -> None:
        """
        On resume from the checkpoint at ``steps``: the evaluation history up to it (``evaluations.npz``; those after
        it are of work being redone) and the best so far (``best.json``, else the history's best), so that the best
        model is replaced only by a better one.
        """
        restore_evaluations(self, steps)
        best = read_best(self.best_folder) if self.best_folder is not None else None
        if best is not None:
            self.best_mean_reward = best["mean_return"]

    def _on_training_start(self) -> None:
        self.segment_start = time.monotonic()
        self.next_eval = (self.num_timesteps // self.steps_between + 1) * self.steps_between
        self.next_eval_seconds = (
            float("inf") if not self.eval_seconds else (self.seconds_before // self.eval_seconds + 1) * self.eval_seconds
        )

    def _on_training_end(self) -> None:
        self.seconds_before, self.segment_start = self.train_seconds(), None

    def _on_step(self) -> bool:
        trained, out_of_time = self.train_seconds(), self.out_of_time()
        if not (self.num_timesteps >= self.next_eval or trained >= self.next_eval_seconds or out_of_time):
            return True
        self.seconds_before, self.segment_start = trained, None  # the clock stops
        best = self.best_mean_reward
        continue_training = self.evaluate()
        if self.best_folder is not None and self.best_mean_reward > best:
            self.save_best()
        if self.after_evaluation is not None:
            continue_training = self.after_evaluation(self) is not False and continue_training
        while self.next_eval <= self.num_timesteps:
            self.next_eval += self.steps_between
        while self.next_eval_seconds <= trained:
            self.next_eval_seconds += self.eval_seconds
        self.segment_start = time.monotonic()
        return continue_training and not out_of_time

    def evaluate(self) -> bool:
        """One evaluation, as SB3's ``EvalCallback`` makes it; ``last_mean_reward`` and ``last_std`` hold its result."""
        continue_training = super()._on_step()
        self.last_std = float(np.std(self.evaluations_results[-1]))
        return continue_training

    def save_best(self) -> None:
        """Keep the model just evaluated as the best, with its statistics and record, swapped in as one folder."""
        tmp = self.best_folder.with_name(self.best_folder.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        self.model.save(tmp / "best_model.zip")
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            vec_normalize.save(str(tmp / "vecnormalize.pkl"))
        write_json_atomically(tmp / "best.json", {"timesteps": int(self.num_timesteps), "mean_return": self.last_mean_reward})
        replace_folder(tmp, self.best_folder)


def read_best(folder: pathlib.Path) -> dict | None:
    """What a best-model folder's ``best.json`` holds: the timesteps and evaluation return of its model (None: none)."""
    path = pathlib.Path(folder) / "best.json"
    return json.loads(path.read_text()) if path.exists() else None
