"""Callbacks for HMFP and its peers: the paper's per-episode curves, and the main job's checkpoints."""

import pathlib
import re
import time

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from sb3_hmfp.checkpoints import fsync_path, write_json_atomically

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
    SB3's ``CheckpointCallback`` (model, replay buffer, VecNormalize statistics every ``save_freq`` calls) plus
    what a resumed run needs to lose nothing: a manifest ``<prefix>_<steps>_steps.json``, written last and
    atomically once the checkpoint's files are flushed to disk, which marks the checkpoint complete and holds the
    training time so far; and retention of the newest ``keep`` complete checkpoints (older ones are deleted).
    The protocol is ``sb3_hmfp.checkpoints``'.

    :param save_freq: checkpoint every this many calls (env steps of one env)
    :param save_path: folder of the checkpoints
    :param train_seconds_before: training time of the earlier pieces of a resumed run
    :param keep: how many complete checkpoints to keep (>= 1)
    :param name_prefix: file-name prefix, as for ``CheckpointCallback``
    """

    def __init__(
        self, save_freq: int, save_path: str, train_seconds_before: float = 0.0, keep: int = 3, name_prefix: str = "hmfp"
    ):
        super().__init__(save_freq, save_path, name_prefix=name_prefix, save_replay_buffer=True, save_vecnormalize=True)
        self.train_seconds_before = train_seconds_before
        self.keep = keep
        self.start = time.monotonic()

    def train_seconds(self) -> float:
        """Training time of the whole run so far (this piece and the earlier ones)."""
        return self.train_seconds_before + time.monotonic() - self.start

    def _on_step(self) -> bool:
        saving = self.n_calls % self.save_freq == 0
        super()._on_step()
        if saving:
            folder = pathlib.Path(self.save_path)
            for path in checkpoint_files(folder, self.name_prefix, int(self.num_timesteps))[:3]:
                if path.exists():  # no statistics without VecNormalize
                    fsync_path(path)
            manifest = pathlib.Path(self._checkpoint_path(extension="json"))
            write_json_atomically(manifest, {"timesteps": int(self.num_timesteps), "train_seconds": self.train_seconds()})
            for steps in complete_checkpoints(pathlib.Path(self.save_path), self.name_prefix)[self.keep :]:
                # The manifest first: a kill midway leaves an unmarked (incomplete) checkpoint, never a marked one
                # whose files are gone.
                for path in reversed(checkpoint_files(pathlib.Path(self.save_path), self.name_prefix, steps)):
                    path.unlink(missing_ok=True)
        return True


def checkpoint_files(folder: pathlib.Path, prefix: str, steps: int) -> list[pathlib.Path]:
    """The files of the checkpoint at ``steps`` (model, replay buffer, statistics, manifest; the manifest last)."""
    return [
        folder / f"{prefix}_{steps}_steps.zip",
        folder / f"{prefix}_replay_buffer_{steps}_steps.pkl",
        folder / f"{prefix}_vecnormalize_{steps}_steps.pkl",
        folder / f"{prefix}_{steps}_steps.json",
    ]


def checkpoint_steps(folder: pathlib.Path, prefix: str, suffix: str) -> list[int]:
    """
    The step counts of the checkpoints in ``folder`` that have a ``<prefix>_<steps>_steps.<suffix>`` file, newest
    first: ``zip`` for those with a model (complete or not), ``json`` for those with a manifest.
    """
    found = []
    for path in folder.glob(f"{prefix}_*_steps.{suffix}"):
        match = re.fullmatch(rf"{re.escape(prefix)}_(\d+)_steps\.{re.escape(suffix)}", path.name)
        if match:
            found.append(int(match.group(1)))
    return sorted(found, reverse=True)


def complete_checkpoints(folder: pathlib.Path, prefix: str = "hmfp") -> list[int]:
    """The step counts of the checkpoints in ``folder`` whose manifest was written (so all their files were), newest first."""
    return checkpoint_steps(folder, prefix, "json")
