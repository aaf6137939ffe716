"""
One training run, under every entry point: the main job (``sb3_hmfp.walker``), the benchmark
(``sb3_hmfp.benchmark``) and its distributed workers. Resumable after a kill at any instant.

The model, its envs and its hyperparameters come from rl-zoo's ``ExperimentManager`` (HMFP with
``hyperparams/hmfp.yml`` or the given config, the others with the configs shipped in ``rl_zoo3``), exactly as
``python -m sb3_hmfp.train`` builds them; evaluations and checkpoints are SB3's callbacks
(``sb3_hmfp.callbacks``: ``EvalCallback`` and ``CheckpointCallback`` with manifests). A :class:`Run` adds the
protocol: a separate deterministic evaluation env every ``eval_freq`` steps (and every ``eval_minutes`` of
training), a checkpoint after every evaluation (and every ``save_freq`` steps), the time and episode budgets, and
a final evaluation of the last (and the best) model on fresh episodes.

Layout of a run folder::

    <run>/checkpoints/<algo>_<steps>_steps.zip, .json, replay buffer, statistics   (the newest checkpoints)
    <run>/best/best_model.zip, vecnormalize.pkl, best.json                         (best evaluation so far)
    <run>/eval/evaluations.npz                                                     (EvalCallback's record)
    <run>/progress.json                                                            (for a progress display)
    <run>/episodes.csv, curve.csv                                  (the curves so far, at every checkpoint)
    <run>/result.json                                                              (once finished)
    <run>/zoo/                     (rl-zoo's log folder: monitor files, the entry; once finished, the last model)
"""

import argparse
import csv
import dataclasses
import json
import os
import pathlib
import resource
import shutil
import time

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_hmfp.callbacks import WALKER_VELOCITY, EpisodeMetricsCallback, RunCheckpointCallback, RunEvalCallback, read_best
from sb3_hmfp.checkpoints import (
    checkpoint_steps,
    complete_checkpoints,
    load_checkpoint,
    newest_manifest,
    restore_folder,
    resume_point,
    save_durably,
    write_json_atomically,
)
from sb3_hmfp.config import evaluation_seed

#: Envs whose observation holds the hull velocity (index, scale): see ``sb3_hmfp.callbacks``.
VELOCITY = {"BipedalWalker-v3": WALKER_VELOCITY, "BipedalWalkerHardcore-v3": WALKER_VELOCITY}


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """
    What one run is.

    :param algo: rl-zoo algorithm name (``hmfp``, ``ppo``, ``ddpg``, ``td3``, ``sac``, ...)
    :param env_id: Gymnasium id
    :param seed: seed of the run (training envs, model; evaluation envs: ``evaluation_seed(seed, 10_000)``, and
        ``evaluation_seed(seed, 20_000)`` for the best model's)
    :param n_timesteps: training budget in env steps
    :param max_episodes: training budget in training episodes (the paper counts episodes), summed over the
        training envs; the run ends at whichever budget comes first (None: steps only)
    :param eval_freq: evaluate (and checkpoint) every this many env steps
    :param eval_episodes: episodes of each periodic evaluation
    :param final_eval_episodes: episodes of the final evaluation
    :param threshold: return whose first reach gives time-to-threshold (None: not measured)
    :param config: yml config for HMFP (None: the project's ``hyperparams/hmfp.yml``)
    :param time_budget: training budget in minutes of training wall-clock (evaluations and checkpoints not
        counted, summed over the pieces of an interrupted run); the run ends at whichever budget comes first
        (None: no time budget)
    :param eval_minutes: also evaluate (and checkpoint) every this many minutes of training wall-clock, so that
        runs of different speeds are all evaluated at the same training times (None: every ``eval_freq`` steps only)
    :param eval_envs: evaluation envs stepped together in one process (at most as many as the periodic or the
        final evaluation has episodes), the policy's forward pass batched over them; SB3's ``evaluate_policy``
        fixes each env's share of the episodes in advance ((n + i) // n_envs), so short episodes are not
        favoured, and the episodes measured are of the same kind as with one env (other ones). How a run is
        evaluated, not what is measured: not part of a folder's protocol
    """

    algo: str
    env_id: str
    seed: int
    n_timesteps: int
    eval_freq: int = 25_000
    eval_episodes: int = 10
    final_eval_episodes: int = 100
    threshold: float | None = None
    config: str | None = None
    max_episodes: int | None = None
    time_budget: float | None = None
    eval_minutes: float | None = None
    eval_envs: int = 10

    @property
    def name(self) -> str:
        return f"{self.algo}_seed{self.seed}"


def _write_csv(path: pathlib.Path, rows: list[dict]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as file:
        if rows:
            # Every key of every row, in order of first appearance (a resumed run's older rows may lack newer keys).
            writer = csv.DictWriter(file, fieldnames=list(dict.fromkeys(key for row in rows for key in row)))
            writer.writeheader()
            writer.writerows(rows)
    os.replace(tmp, path)


def write_curves(run_dir: pathlib.Path, state: dict) -> None:
    """
    Write a run's evaluation curve and per-episode metrics (``curve.csv``, ``episodes.csv``) from its state.
    Done at every checkpoint, not only at the end, so that an unfinished run (a long one stopped at the end
    of its process, to be resumed later) can be committed and reported without its git-ignored checkpoint.

    :param run_dir: the run's folder
    :param state: the run's state, as its checkpoints' manifests hold it
    """
    _write_csv(run_dir / "curve.csv", state["curve"])
    _write_csv(run_dir / "episodes.csv", state["episodes"])


def read_csv(path: pathlib.Path) -> list[dict]:
    """The rows of a run's ``curve.csv`` or ``episodes.csv`` as its state holds them (numbers as numbers; none: no file)."""

    def cell(value: str) -> int | float | str | None:
        for number in (int, float):
            try:
                return number(value)
            except ValueError:
                pass
        return value or None

    if not path.exists():
        return []
    with open(path, newline="") as file:
        return [{key: cell(value) for key, value in row.items()} for row in csv.DictReader(file)]


def read_curves(run_dir: pathlib.Path, algo: str | None = None) -> dict | None:
    """
    A run's state as far as it is known: its newest checkpoint's, else its evaluation curve and training episodes
    from ``curve.csv`` and ``episodes.csv`` (a committed folder, whose checkpoints are not); None: neither.

    :param algo: as for :func:`read_state`
    """
    state = read_state(run_dir, algo)
    if state is None and (run_dir / "curve.csv").exists():
        state = {"curve": read_csv(run_dir / "curve.csv"), "episodes": read_csv(run_dir / "episodes.csv")}
    return state


def peak_memory_mb() -> float:
    """Peak resident memory of this process, in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def recorded_entry(name: str | None, entries: dict) -> dict | None:
    """Entry ``name`` of a yml file's ``entries`` as a run records it (JSON types, sorted keys; None: no entry)."""
    return None if name is None else json.loads(json.dumps(entries[name], sort_keys=True, default=str))


def config_entry(spec: RunSpec) -> tuple[str | None, dict]:
    """
    The name of the config entry a run trains with (``sb3_hmfp.zoo.cli.config_entry_name``: the env's own, else an
    earlier version's, else the file's ``default``; None: no such yml file or entry) and the file's entries.
    """
    from sb3_hmfp.checks import read_yml
    from sb3_hmfp.zoo.cli import config_entry_name, config_path

    path = config_path(spec.algo, spec.config if spec.algo == "hmfp" else None)
    if path is None or not path.is_file():
        return None, {}
    entries = read_yml(path)
    return config_entry_name(entries, spec.env_id, earlier_version=True), entries


def run_hyperparams(spec: RunSpec) -> dict | None:
    """
    The config entry a run trains with, as its yml file holds it now (:func:`config_entry`, recorded as
    :func:`recorded_entry` records it; None: no such file or entry). Kept with the run's checkpoints and result, so
    that a later change is seen.
    """
    return recorded_entry(*config_entry(spec))


def read_result(run_dir: pathlib.Path) -> dict | None:
    """What the run's ``result.json`` holds (None: the run has not finished)."""
    path = run_dir / "result.json"
    return json.loads(path.read_text()) if path.exists() else None


def out_of_time(train_seconds: float, spec: RunSpec) -> bool:
    """Whether ``train_seconds`` of training have used up ``spec``'s time budget (never, without one)."""
    return spec.time_budget is not None and train_seconds >= spec.time_budget * 60


def is_finished(result: dict, spec: RunSpec) -> bool:
    """Whether a run's result already covers ``spec``'s budget (steps, episodes or training time when it has them)."""
    if result["timesteps"] >= spec.n_timesteps:
        return True
    if out_of_time(result.get("train_seconds", 0.0), spec):
        return True
    return spec.max_episodes is not None and result.get("episodes", 0) >= spec.max_episodes


def stop_reason(timesteps: int, episodes: int, train_seconds: float, spec: RunSpec) -> str:
    """Which of ``spec``'s budgets ended the run: ``"time_budget"``, ``"n_timesteps"`` or ``"max_episodes"``."""
    if out_of_time(train_seconds, spec):
        return "time_budget"
    if spec.max_episodes is not None and episodes >= spec.max_episodes and timesteps < spec.n_timesteps:
        return "max_episodes"
    return "n_timesteps"


def read_state(run_dir: pathlib.Path, algo: str | None = None) -> dict | None:
    """
    The state that the run's newest checkpoint holds, its files not read back (None: no checkpoint).

    :param algo: the run's algorithm, its checkpoints' prefix (None: a benchmark run's, from its folder's name)
    """
    return newest_manifest(run_dir / "checkpoints", algo or run_dir.name.rsplit("_seed", 1)[0])


def has_checkpoint(run_dir: pathlib.Path, algo: str | None = None) -> bool:
    """Whether the run has a checkpoint with its manifest written, read back or not (``algo``: as for ``read_state``)."""
    return bool(complete_checkpoints(run_dir / "checkpoints", algo or run_dir.name.rsplit("_seed", 1)[0]))


def _experiment(spec: RunSpec, run_dir: pathlib.Path, **options):
    from sb3_hmfp.config import DEFAULT_HYPERPARAMS
    from sb3_hmfp.zoo.experiment import experiment_manager

    config = (spec.config or str(DEFAULT_HYPERPARAMS)) if spec.algo == "hmfp" else None
    return experiment_manager(
        # args.yml as rl-zoo's train writes it, as far as rl-zoo's enjoy reads it (no command-line env_kwargs).
        argparse.Namespace(**dataclasses.asdict(spec), hyperparams=config, env_kwargs=None),
        spec.algo,
        spec.env_id,
        run_dir / "zoo",
        n_timesteps=spec.n_timesteps,
        seed=spec.seed,
        config=config,
        **options,
    )


class Run:
    """
    One run, set up from its newest complete checkpoint when it has one: the model and envs from rl-zoo's
    ``ExperimentManager``, the state its checkpoints' manifests hold (training seconds, evaluation curve, training
    episodes, config entry), SB3's callbacks that evaluate (:class:`~sb3_hmfp.callbacks.RunEvalCallback`) and
    checkpoint after each evaluation and every ``save_freq`` steps
    (:class:`~sb3_hmfp.callbacks.RunCheckpointCallback`), and the end of the run: its final evaluations and
    ``result.json``.

    :param spec: the run
    :param run_dir: its folder
    :param parent_pid: the process to outlive no longer than (None: nothing is watched)
    :param started: ``time.monotonic()`` when the run's process started its work, from which its wall-clock counts
        (None: now)
    :param save_freq: also checkpoint every this many env steps (0: after each evaluation only)
    :param keep: how many of the newest complete checkpoints to keep
    :param eval_seed: the evaluation envs are seeded with ``evaluation_seed(spec.seed, eval_seed)``, the best
        model's final ones with ``evaluation_seed(spec.seed, 2 * eval_seed)``
    :param tensorboard_log: TensorBoard folder (empty: none)
    :param progress_bar: show SB3's progress bar
    :param verbose: verbosity of the model
    :param device: torch device of the model
    :param previous: the checkpoint to resume from, as :func:`~sb3_hmfp.checkpoints.resume_point` gave it to a
        caller that has read it already (None: the newest complete one in ``run_dir``, if any)
    """

    def __init__(
        self,
        spec: RunSpec,
        run_dir: pathlib.Path,
        parent_pid: int | None = None,
        started: float | None = None,
        save_freq: int = 0,
        keep: int = 2,
        eval_seed: int = 10_000,
        tensorboard_log: str = "",
        progress_bar: bool = False,
        verbose: int = 0,
        device: str = "cpu",
        previous: tuple[int, dict] | None = None,
    ) -> None:
        from sb3_hmfp.zoo.experiment import setup

        started = time.monotonic() if started is None else started
        self.spec, self.run_dir, self.parent_pid, self.started = spec, run_dir, parent_pid, started
        self.eval_seed, self.progress_bar = eval_seed, progress_bar
        checkpoints = run_dir / "checkpoints"
        restore_folder(run_dir / "best")
        previous = previous or resume_point(checkpoints, spec.algo)
        if previous is None and has_checkpoint(run_dir, spec.algo):
            raise ValueError(
                f"{run_dir}: none of its checkpoints reads back (see the warnings above); move the folder away "
                "to run it again from the start"
            )
        entry_name, entries = config_entry(spec)
        # A manifest of the main job's from before it held the run's state has its training time only.
        self.state = {"train_seconds": 0.0, "curve": [], "episodes": []}
        self.state.update(previous[1] if previous else {"hyperparams": recorded_entry(entry_name, entries)})
        self.state.pop("files", None), self.state.pop("timesteps", None)  # the checkpoint's own, not the run's
        self.state.setdefault("config_entry", entry_name)
        # Wall-clock of the whole run (set-up, training, evaluations, checkpoints), summed over the processes that
        # ran it: what a user waits for. Time after the last checkpoint of a killed process is not counted.
        # A run resumed from a checkpoint made before wall-clock was recorded has none (None), not a partial figure.
        self.wall_before = self.state.get("wall_seconds", 0.0 if previous is None else None)
        options = dict(tensorboard_log=tensorboard_log, verbose=verbose, device=device)
        self.experiment = _experiment(spec, run_dir, **options)
        self.model = setup(self.experiment)
        self.resumed = previous is not None
        if previous is not None:
            self.model = load_checkpoint(self.model, checkpoints, previous[0], spec.algo)
            print(f"Resuming from {checkpoints / f'{spec.algo}_{previous[0]}_steps.zip'} ({previous[0]} steps)", flush=True)
        # One set of evaluation envs for the periodic and the final evaluations, whose episodes follow on from each
        # other.
        n_eval_envs = min(spec.eval_envs, max(spec.eval_episodes, spec.final_eval_episodes))
        self.eval_env = self.experiment.create_envs(n_eval_envs, eval_env=True)
        self.eval_env.seed(evaluation_seed(spec.seed, eval_seed))
        self.metrics = EpisodeMetricsCallback(velocity=VELOCITY.get(spec.env_id))
        self.metrics.episodes = self.state["episodes"]
        self.evaluation = RunEvalCallback(
            self.eval_env,
            spec.eval_episodes,
            spec.eval_freq,
            best_model_save_path=run_dir / "best",
            log_path=run_dir / "eval",
            eval_seconds=spec.eval_minutes * 60 if spec.eval_minutes else None,
            time_budget=spec.time_budget * 60 if spec.time_budget is not None else None,
            train_seconds=self.state["train_seconds"],
            after_evaluation=self.record_evaluation,
        )
        if previous is not None:
            self.evaluation.restore(previous[0])
        every = max(save_freq // self.model.n_envs, 1) if save_freq else 0  # SB3 counts the calls of one env
        self.checkpoint = RunCheckpointCallback(every, str(checkpoints), self.checkpoint_state, keep, name_prefix=spec.algo)
        self.clock = {"start": time.monotonic(), "steps_at_start": int(self.model.num_timesteps)}

    def wall_seconds(self) -> float | None:
        return None if self.wall_before is None else round(self.wall_before + time.monotonic() - self.started, 2)

    def episodes_left(self) -> bool:
        return self.spec.max_episodes is None or len(self.state["episodes"]) < self.spec.max_episodes

    def checkpoint_state(self) -> dict:
        """What each checkpoint's manifest holds besides its files: the run's state."""
        self.state["train_seconds"] = round(self.evaluation.train_seconds(), 2)
        self.state["wall_seconds"] = self.wall_seconds()
        return self.state

    def record_evaluation(self, evaluation: RunEvalCallback) -> bool:
        """A periodic evaluation, recorded in the curve by the checkpoint saved after it."""
        self.state["curve"].append(
            {
                "timesteps": int(self.model.num_timesteps),
                "train_seconds": round(evaluation.train_seconds(), 2),
                "wall_seconds": self.wall_seconds(),
                "mean_return": evaluation.last_mean_reward,
                "std_return": evaluation.last_std,
            }
        )
        self.save_checkpoint()
        self.progress("running")
        return True

    def save_checkpoint(self) -> None:
        self.checkpoint.save()
        write_curves(self.run_dir, self.state)

    def evaluate(self, n_episodes: int, agent, env) -> tuple[float, float, list[float]]:
        """Mean, std and returns of ``n_episodes`` deterministic episodes of ``agent`` on ``env``."""
        from stable_baselines3.common import evaluation

        returns, _ = evaluation.evaluate_policy(
            agent, env, n_eval_episodes=n_episodes, deterministic=True, return_episode_rewards=True
        )
        return float(np.mean(returns)), float(np.std(returns)), [float(r) for r in returns]

    def evaluate_best(self, n_episodes: int) -> tuple[float, float, list[float]] | None:
        """The best-evaluated model, loaded from its folder with its own normalisation, on fresh episodes."""
        from sb3_hmfp.pretrained import frozen_statistics

        folder = self.run_dir / "best"
        if read_best(folder) is None:
            return None
        agent = type(self.model).load(folder / "best_model.zip", device="cpu")
        env = self.experiment.create_envs(min(self.spec.eval_envs, n_episodes), eval_env=True, no_log=True)
        if (folder / "vecnormalize.pkl").exists():
            env = frozen_statistics(folder / "vecnormalize.pkl", env)
        env.seed(evaluation_seed(self.spec.seed, 2 * self.eval_seed))
        try:
            return self.evaluate(n_episodes, agent, env)
        finally:
            env.close()

    def progress(self, status: str) -> None:
        """Write ``progress.json``, which the benchmark's progress display reads."""
        last = self.state["curve"][-1] if self.state["curve"] else None
        trained = self.model.num_timesteps - self.clock["steps_at_start"]
        seconds = time.monotonic() - self.clock["start"]
        write_json_atomically(
            self.run_dir / "progress.json",
            {
                "run": self.spec.name,
                "status": status,
                "timesteps": int(self.model.num_timesteps),
                "n_timesteps": self.spec.n_timesteps,
                "episodes": len(self.state["episodes"]),
                "max_episodes": self.spec.max_episodes,
                "train_seconds": round(self.evaluation.train_seconds(), 2),
                "time_budget": self.spec.time_budget,
                "last_eval": None if last is None else last["mean_return"],
                "steps_per_second": trained / seconds if seconds > 0 and trained > 0 else None,
            },
        )

    def train(self) -> None:
        """Train what is left of the run's budgets, evaluating and checkpointing on the protocol's schedule."""
        self.progress("running")
        remaining = self.spec.n_timesteps - self.model.num_timesteps
        if remaining > 0 and self.episodes_left() and not self.evaluation.out_of_time():
            self.model.learn(
                remaining,
                callback=[self.metrics, self.evaluation, self.checkpoint, BudgetCallback(self), *self.experiment.callbacks],
                reset_num_timesteps=not self.resumed,
                log_interval=1000,
                progress_bar=self.progress_bar,
            )
        else:
            self.checkpoint.init_callback(self.model)
        self.save_checkpoint()

    def finish(self, evaluate_best: bool = True) -> dict:
        """
        The final evaluations of the last and (with ``evaluate_best``) the best model, written with the run's figures
        to ``result.json``.
        """
        import torch as th
        from stable_baselines3.common.vec_env import sync_envs_normalization

        spec, state, model = self.spec, self.state, self.model
        sync_envs_normalization(model.get_env(), self.eval_env)
        mean, std, returns = self.evaluate(spec.final_eval_episodes, model, self.eval_env)
        best_final = self.evaluate_best(spec.final_eval_episodes) if evaluate_best else None
        best = read_best(self.run_dir / "best")
        reached = [point for point in state["curve"] if spec.threshold is not None and point["mean_return"] >= spec.threshold]
        timesteps = int(model.num_timesteps)
        result = {
            "spec": dataclasses.asdict(spec),
            "timesteps": timesteps,
            "train_seconds": round(state["train_seconds"], 2),
            "steps_per_second": timesteps / state["train_seconds"] if state["train_seconds"] > 0 else None,
            "stopped_by": stop_reason(timesteps, len(state["episodes"]), state["train_seconds"], spec),
            "final_mean_return": mean,
            "final_std_return": std,
            "final_returns": returns,
            "episodes": len(state["episodes"]),
            # The model of the best periodic evaluation (selected on eval_episodes), re-evaluated on fresh episodes.
            "best_eval_timesteps": best["timesteps"] if best else None,
            "best_eval_return": best["mean_return"] if best else None,
            "best_mean_return": best_final[0] if best_final else None,
            "best_std_return": best_final[1] if best_final else None,
            "best_returns": best_final[2] if best_final else None,
            "threshold": spec.threshold,
            "threshold_timesteps": reached[0]["timesteps"] if reached else None,
            "threshold_seconds": reached[0]["train_seconds"] if reached else None,
            "threshold_wall_seconds": reached[0].get("wall_seconds") if reached else None,
            "peak_memory_mb": round(peak_memory_mb(), 1),
            "torch_threads": th.get_num_threads(),  # the threads of this process, the last piece of a resumed run
            # Algorithms without a Q-critic (PPO, A2C...) report their value loss in the critic-loss panel.
            "critic_loss_key": "train/critic_loss" if hasattr(model.policy, "critic") else "train/value_loss",
            # The config entry it trained with (:func:`run_hyperparams`; None for a run started before it was recorded).
            "hyperparams": state.get("hyperparams"),
            # The name of that entry: the env's own, or an earlier version's (rl-zoo's HalfCheetah-v4 for HalfCheetah-v5).
            "config_entry": state.get("config_entry"),
        }
        result["wall_seconds"] = self.wall_seconds()
        # The last model in rl-zoo's layout too (<run>/zoo/<algo>/<env>_<n>/<env>.zip, its statistics beside its
        # config), which rl-zoo's enjoy and record_video read: python -m sb3_hmfp.enjoy ... -f <run>
        self.experiment.save_trained_model(model)
        # curve.csv and episodes.csv: written by the last save_checkpoint()
        write_json_atomically(self.run_dir / "result.json", result)
        self.progress("finished")
        return result

    def close(self) -> None:
        self.model.get_env().close()
        self.eval_env.close()


class BudgetCallback(BaseCallback):
    """
    Ends ``run``'s training when its episode budget is used up, and its process as soon as the benchmark process
    that started it is gone.
    """

    def __init__(self, run: Run) -> None:
        super().__init__()
        self.run = run

    def _on_step(self) -> bool:
        if self.run.parent_pid is not None and os.getppid() != self.run.parent_pid:
            # The benchmark process that started this run was killed: stop now, as it would have had us stop,
            # rather than go on as an orphan (a restarted benchmark would run this run twice). Given by the
            # benchmark process rather than read here: a benchmark killed while this process started would
            # otherwise leave an orphan whose parent is already init, which nothing stops.
            os._exit(1)
        return self.run.episodes_left()


#: The files of a run that hold its results (a finished run's, what a report needs; no checkpoint).
RESULT_FILES = ("result.json", "curve.csv", "episodes.csv")


def check_same_config(
    run_dir: pathlib.Path,
    spec: RunSpec,
    remedy: str = "move the folder away to run it with the current config, or give the config it ran with",
) -> None:
    """
    Refuse a run whose result or newest checkpoint was made with another config entry than its yml file holds now
    (a changed shipped ``hmfp.yml`` entry, another rl-zoo release's config): resumed, it would mix two configs;
    finished, it would stand for a config it did not run. A run from before the entry was recorded passes.

    :param remedy: what the error tells the user to do
    :raises UsageError: naming the run and the changed keys
    """
    from sb3_hmfp.checks import UsageError, changed_keys
    from sb3_hmfp.hmfp.hyperparameters import with_current_names

    result = read_result(run_dir)
    trained_with = (result if result is not None else read_state(run_dir, spec.algo) or {}).get("hyperparams")
    if trained_with is None:
        return
    # An entry written with the earlier names of renamed parameters is the same entry.
    current = run_hyperparams(spec)
    trained_with, current = with_current_names(trained_with), current and with_current_names(current)
    if trained_with != current:
        changed = changed_keys(trained_with, current or {})
        raise UsageError(
            f"{run_dir} was trained with another {spec.algo} config for {spec.env_id} than its yml file holds now "
            f"(changed: {', '.join(changed) or 'the entry is gone'}): {remedy}"
        )


def check_resumable(run_dir: pathlib.Path, spec: RunSpec) -> None:
    """
    Refuse, before anything runs, a run that cannot go on as asked: one made with another config entry
    (:func:`check_same_config`), or one whose folder records results (:data:`RESULT_FILES`) that this budget goes
    beyond with no checkpoint to go on from (a result folder committed without its git-ignored checkpoints, on a
    fresh clone: started from 0 instead, the run would overwrite the results it was meant to extend).

    :raises UsageError: naming the run and what is wrong
    """
    from sb3_hmfp.checks import UsageError

    recorded = [name for name in RESULT_FILES if (run_dir / name).exists()]
    checkpointed = has_checkpoint(run_dir, spec.algo)
    if not recorded and not checkpointed:
        return
    check_same_config(run_dir, spec)
    result = read_result(run_dir)
    if recorded and not checkpointed and not (result is not None and is_finished(result, spec)):
        raise UsageError(
            f"{run_dir} holds results ({', '.join(recorded)}) but no checkpoint to go on from (checkpoints are "
            "git-ignored and stay on the machine that ran it): resume it there, or move the folder away to run it "
            "again from the start"
        )


def train_run(spec: RunSpec, run_dir: str | pathlib.Path, parent_pid: int | None = None, torch_threads: int = 1) -> dict:
    """
    Train, evaluate and checkpoint one run in ``run_dir`` until its budget, resuming from its newest complete
    checkpoint; a run already finished at that budget is not touched.

    :param parent_pid: the process that started this one for the run: the run stops as soon as it is gone (None:
        nothing is watched)
    :param torch_threads: torch's intra-op threads while the run trains and evaluates (1: on the 2-core AMD EPYC a
        second thread gave one Hardcore run alone 1.02x the speed, where two one-thread runs side by side each kept
        the speed of one alone)
    :return: the run's result (also in ``result.json``)
    """
    import torch as th

    started = time.monotonic()  # after the process's start and imports (a few seconds, not counted)
    th.set_num_threads(torch_threads)
    run_dir = pathlib.Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    result = read_result(run_dir)
    if result is not None and is_finished(result, spec):
        return result
    run = Run(spec, run_dir, parent_pid, started)
    try:
        run.train()
        return run.finish()
    finally:
        run.close()


# The main job's folder (``python -m sb3_hmfp.walker``): one run, its model and statistics saved beside it and a
# summary once finished; a folder that holds a run is continued only when asked (``resume``), replaced only when
# asked (``overwrite``).

#: What a main-job run writes in its folder, besides its model (``<name>.zip``).
MAIN_JOB_FILES = (
    "checkpoints",
    "eval",
    "best",
    "tb",
    "zoo",
    "summary.json",
    "vecnormalize.pkl",
    "result.json",
    "curve.csv",
    "episodes.csv",
    "progress.json",
)


def held_run_files(output: pathlib.Path, models_only: bool = False) -> list[str]:
    """The files and folders of a main-job run that ``output`` holds (empty: none); ``models_only``: its models only."""
    models = {p.name for p in output.glob("hmfp_*.zip")}
    summary = output / "summary.json"
    try:
        named = json.loads(summary.read_text()).get("model") if summary.exists() else None
    except (OSError, json.JSONDecodeError):
        named = None
    if named and (output / named).exists():
        models.add(named)  # a model saved under another name
    if models_only:
        return sorted(models)
    return [name for name in MAIN_JOB_FILES if (output / name).exists()] + sorted(models)


def prepare_output(output: pathlib.Path, resume: bool, overwrite: bool) -> None:
    """
    Refuse to start a fresh run in a folder that holds one (it would mix the two), unless asked to resume it or
    to overwrite it (then the old run's files are deleted first).

    :raises UsageError: for a folder that holds a run, without ``resume`` or ``overwrite``; for an output path that
        is a file
    """
    from sb3_hmfp.checks import UsageError

    if output.exists() and not output.is_dir():
        raise UsageError(f"--output {output} is a file, not a folder")
    held = held_run_files(output)
    if not held or resume:
        return
    if not overwrite:
        raise UsageError(
            f"{output} holds a run already ({', '.join(held)}): continue it with --resume, or replace it with --overwrite"
        )
    for name in held:
        path = output / name
        shutil.rmtree(path) if path.is_dir() else path.unlink()


def read_finished_summary(output: pathlib.Path, n_timesteps: int) -> dict | None:
    """The summary of a main-job run in ``output`` that has trained ``n_timesteps`` steps or more, else None."""
    try:
        summary = json.loads((output / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and summary.get("timesteps", 0) >= n_timesteps else None


def main_job_resume_point(output: pathlib.Path, spec: RunSpec) -> tuple[int, dict] | None:
    """
    The checkpoint a main-job run asked to resume goes on from (None: it starts afresh). A folder that holds only
    what a run killed before its first complete checkpoint left is emptied first; a checkpoint found is checked
    against the config it is resumed with.

    :raises UsageError: for a folder that holds a run but no complete checkpoint that reads back (a finished run,
        or checkpoints that no longer read: starting afresh would mix a new run with the old one, or delete what
        might still be saved by hand); for a checkpoint made with another config entry
    """
    from sb3_hmfp.checks import UsageError
    from sb3_hmfp.config import DEFAULT_HYPERPARAMS, load_entry, normalize_kwargs

    checkpoints = output / "checkpoints"
    normalize = normalize_kwargs(load_entry(spec.env_id, spec.config or DEFAULT_HYPERPARAMS)) is not None
    previous = resume_point(checkpoints, "hmfp", normalize)
    if previous is not None:
        check_same_config(output, spec, "--overwrite starts afresh with it, or give the config it ran with")
        return previous
    if not held_run_files(output):
        return None
    if (
        (output / "summary.json").exists()
        or held_run_files(output, models_only=True)
        or complete_checkpoints(checkpoints)
        or len(checkpoint_steps(checkpoints, "hmfp", "zip")) > 1
    ):
        raise UsageError(f"{output} holds a run but no complete checkpoint to resume from: --overwrite starts afresh")
    # No manifest was ever written, and the files of at most one checkpoint, cut short, are there: nothing to
    # resume, nothing worth keeping.
    print(f"No complete checkpoint in {checkpoints}: starting afresh")
    prepare_output(output, resume=False, overwrite=True)
    return None


def train_main_job(
    spec: RunSpec,
    output: pathlib.Path,
    model_file: str,
    resume: bool = False,
    overwrite: bool = False,
    save_freq: int = 50_000,
    keep: int = 3,
    progress_bar: bool = True,
    verbose: int = 0,
) -> dict:
    """
    Train HMFP run ``spec`` in ``output`` (from its newest complete checkpoint with ``resume``), save its model and
    statistics there, evaluate it and write its summary. A finished run asked to resume is left as it is.

    :param model_file: file name of the saved model, ``.zip`` included
    :param resume: continue the run that ``output`` holds
    :param overwrite: start afresh in a folder that holds a run, deleting it
    :param save_freq: checkpoint every this many env steps
    :param keep: how many of the newest complete checkpoints to keep
    :return: the summary (mean and std of the final evaluation, steps, training seconds summed over the pieces of a
        resumed run), also written to ``output/summary.json``
    """
    import torch as th

    th.set_num_threads(1)
    prepare_output(output, resume, overwrite)
    finished = read_finished_summary(output, spec.n_timesteps) if resume else None
    if finished is not None:  # resuming a finished run changes nothing: its model and summary stay as they are
        print(f"{output} is finished ({finished['timesteps']} steps of {spec.n_timesteps}): nothing to resume")
        return finished
    restore_folder(output / "best")
    previous = main_job_resume_point(output, spec) if resume else None
    run = Run(
        spec,
        output,
        previous=previous,
        save_freq=save_freq,
        keep=keep,
        eval_seed=1000,
        tensorboard_log=str(output / "tb"),
        progress_bar=progress_bar,
        verbose=verbose,
        device="auto",
    )
    try:
        run.train()
        model_path = output / model_file
        save_durably(run.model.save, model_path)
        vec_normalize = run.model.get_vec_normalize_env()  # under the entry's frame stack, if it has one
        if vec_normalize is not None:
            save_durably(lambda path: vec_normalize.save(str(path)), output / "vecnormalize.pkl")
        result = run.finish(evaluate_best=False)
    finally:
        run.close()
    summary = {
        "env_id": spec.env_id,
        "timesteps": result["timesteps"],
        "train_seconds": round(result["train_seconds"], 1),
        "final_eval_episodes": spec.final_eval_episodes,
        "mean_return": result["final_mean_return"],
        "std_return": result["final_std_return"],
        "seed": spec.seed,
        "model": model_file,
    }
    write_json_atomically(output / "summary.json", summary)
    print(
        f"{spec.env_id}: mean return {summary['mean_return']:.1f} +/- {summary['std_return']:.1f} over "
        f"{spec.final_eval_episodes} episodes after {summary['timesteps']} steps ({summary['train_seconds']:.0f} s); "
        f"model saved to {model_path}"
    )
    return summary
