"""The main job (``python -m sb3_hmfp.walker``) and the config reader, on a cheap environment."""

import argparse
import json
import os
import pathlib
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from envs import needs_missing_mujoco

from sb3_hmfp import HMFP
from sb3_hmfp.config import DEFAULT_HYPERPARAMS, load_entry, normalize_kwargs, to_hmfp_kwargs
from sb3_hmfp.walker import main, train_walker


@pytest.fixture
def tiny_config(tmp_path):
    path = tmp_path / "hmfp.yml"
    entry = dict(
        n_timesteps=512,
        policy="MlpPolicy",
        n_envs=2,
        normalize="dict(norm_obs=True, norm_reward=False)",
        n_steps=64,
        batch_size=64,
        n_off_policy_updates=4,
        learning_starts=0,
        learning_rate="lin_1e-3",
        policy_kwargs="dict(net_arch=dict(pi=[32], vf=[32], qf=[32]), activation_fn=nn.ReLU)",
    )
    path.write_text(yaml.safe_dump({"Pendulum-v1": entry}))
    return path


def test_trains_evaluates_saves_and_resumes(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    common = dict(
        env_id="Pendulum-v1",
        hyperparams=tiny_config,
        eval_freq=256,
        eval_episodes=1,
        final_eval_episodes=2,
        save_freq=256,
        progress_bar=False,
    )
    summary = train_walker(output, **common)
    assert summary["timesteps"] == 512
    assert json.loads((output / "summary.json").read_text())["mean_return"] == summary["mean_return"]
    assert summary["model"] == "hmfp_Pendulum-v1.zip"  # named after the env it was trained on
    for name in [
        "hmfp_Pendulum-v1.zip",
        "vecnormalize.pkl",
        "eval/evaluations.npz",
        "checkpoints/hmfp_512_steps.zip",
        "checkpoints/hmfp_replay_buffer_512_steps.pkl",
        "checkpoints/hmfp_vecnormalize_512_steps.pkl",
        "checkpoints/hmfp_512_steps.json",  # the manifest: the checkpoint is complete
    ]:
        assert (output / name).exists(), name
    model = HMFP.load(output / "hmfp_Pendulum-v1.zip")
    assert model.policy.qf_arch == [32]

    summary = train_walker(output, n_timesteps=768, resume=True, **common)
    assert "Resuming from" in capsys.readouterr().out
    assert summary["timesteps"] == 768
    # TensorBoard logs under the env's name (rl-zoo's layout); the resumed piece logs on into the same run's folder.
    assert [path.relative_to(output / "tb").as_posix() for path in (output / "tb").glob("*/*")] == ["Pendulum-v1/HMFP_1"]


def test_enjoy_plays_a_finished_run_from_its_zoo_folder(tmp_path, tiny_config, capsys):
    """A run's last model is saved in rl-zoo's layout too, where rl-zoo's enjoy and record_video read it."""
    from sb3_hmfp.enjoy import main as enjoy_main

    output = tmp_path / "run"
    train_walker(output, "Pendulum-v1", hyperparams=tiny_config, eval_freq=256, final_eval_episodes=1, progress_bar=False)
    (saved,) = (output / "zoo").glob("hmfp/Pendulum-v1_*/Pendulum-v1.zip")
    assert HMFP.load(saved).num_timesteps == 512
    assert (saved.parent / "Pendulum-v1" / "vecnormalize.pkl").exists()
    capsys.readouterr()
    for folder in (output / "zoo", output):  # the run's own folder stands for its zoo folder
        enjoy_main(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(folder), "--no-render", "-n", "400"])
        assert "Mean reward:" in capsys.readouterr().out


def test_the_entrys_callbacks_run(tmp_path, tiny_config):
    entries = yaml.safe_load(tiny_config.read_text())
    stop = {"stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes": dict(max_episodes=1)}
    entries["Pendulum-v1"]["callback"] = [stop]  # one 200-step episode per env: 400 of the 512 steps
    tiny_config.write_text(yaml.safe_dump(entries))
    summary = train_walker(tmp_path / "run", "Pendulum-v1", hyperparams=tiny_config, eval_freq=256, final_eval_episodes=1)
    assert summary["timesteps"] == 400


def test_the_entry_is_read_as_rl_zoo_reads_it_frame_stack_included(tmp_path, tiny_config):
    """The main job builds its model and envs with rl-zoo's ExperimentManager, so every key of an entry counts."""
    entries = yaml.safe_load(tiny_config.read_text())
    entries["Pendulum-v1"]["frame_stack"] = 2
    del entries["Pendulum-v1"]["normalize"]  # VecFrameStack over VecNormalize: SB3's replay buffers take unstacked originals
    tiny_config.write_text(yaml.safe_dump(entries))
    output = tmp_path / "run"
    train_walker(output, "Pendulum-v1", hyperparams=tiny_config, eval_freq=256, eval_episodes=1, final_eval_episodes=1)
    assert HMFP.load(output / "hmfp_Pendulum-v1.zip").observation_space.shape == (6,)  # two stacked frames of 3
    (params,) = (output / "zoo").glob("hmfp/Pendulum-v1_*/Pendulum-v1")
    assert yaml.unsafe_load((params / "args.yml").read_text())["hyperparams"] == str(tiny_config)
    assert dict(yaml.unsafe_load((params / "config.yml").read_text()))["frame_stack"] == 2


def test_training_and_evaluation_envs_take_the_entrys_env_kwargs(tmp_path, tiny_config):
    """rl-zoo gives evaluation envs only the command line's env_kwargs: a run would be evaluated on another env."""
    import inspect

    from rl_zoo3.exp_manager import ExperimentManager

    from sb3_hmfp.zoo.experiment import experiment_manager, setup

    if "env_kwargs" not in inspect.getsource(ExperimentManager._preprocess_hyperparams):
        pytest.skip("this rl-zoo reads env_kwargs from its command line only, not from an entry")
    entries = yaml.safe_load(tiny_config.read_text())
    entries["Pendulum-v1"]["env_kwargs"] = dict(g=5.0)
    tiny_config.write_text(yaml.safe_dump(entries))
    experiment = experiment_manager(argparse.Namespace(), "hmfp", "Pendulum-v1", tmp_path, 512, 0, config=tiny_config)
    model = setup(experiment)
    eval_env = experiment.create_envs(2, eval_env=True)
    assert [env.unwrapped.g for env in model.get_env().venv.envs] == [5.0, 5.0]
    assert [env.unwrapped.g for env in eval_env.venv.envs] == [5.0, 5.0]


def test_a_new_run_ignores_statistics_in_the_working_directory(tmp_path, tiny_config, monkeypatch):
    """rl-zoo reads <env>/vecnormalize.pkl relative to the working directory for a run without a trained agent."""
    (tmp_path / "Pendulum-v1").mkdir()
    (tmp_path / "Pendulum-v1" / "vecnormalize.pkl").write_bytes(b"another run's statistics")
    monkeypatch.chdir(tmp_path)
    summary = train_walker(tmp_path / "run", "Pendulum-v1", hyperparams=tiny_config, eval_freq=256, final_eval_episodes=1)
    assert summary["timesteps"] == 512


def test_evaluations_step_several_envs_together(tmp_path, tiny_config, monkeypatch):
    import stable_baselines3.common.callbacks as callbacks
    import stable_baselines3.common.evaluation as evaluation
    from stable_baselines3.common.evaluation import evaluate_policy

    calls = []

    def recording(model, env, n_eval_episodes=10, **kwargs):
        calls.append((env.num_envs, n_eval_episodes))
        return evaluate_policy(model, env, n_eval_episodes=n_eval_episodes, **kwargs)

    monkeypatch.setattr(callbacks, "evaluate_policy", recording)  # EvalCallback's periodic evaluations
    monkeypatch.setattr(evaluation, "evaluate_policy", recording)  # the final one
    common = dict(env_id="Pendulum-v1", hyperparams=tiny_config, eval_freq=256, save_freq=256, progress_bar=False)
    train_walker(tmp_path / "run", eval_episodes=2, final_eval_episodes=5, eval_envs=3, **common)
    assert calls == [(3, 2), (3, 2), (3, 5)]
    calls.clear()  # never more envs than the evaluations have episodes
    train_walker(tmp_path / "small", eval_episodes=1, final_eval_episodes=2, eval_envs=3, **common)
    assert calls == [(2, 1), (2, 1), (2, 2)]


def test_command_line_runs(tmp_path, tiny_config):
    main(
        [
            "--env",
            "Pendulum-v1",
            "--hyperparams",
            str(tiny_config),
            "-n",
            "128",
            "--output",
            str(tmp_path / "cli"),
            "--eval-freq",
            "128",
            "--eval-episodes",
            "1",
            "--final-eval-episodes",
            "1",
            "--no-progress-bar",
            "--name",
            "pendulum_agent",
        ]
    )
    assert (tmp_path / "cli" / "pendulum_agent.zip").exists()


def test_missing_entry_names_the_file_and_its_entries(tiny_config):
    with pytest.raises(KeyError, match=r"hmfp.yml has no entry for 'Hopper-v4'; its entries are: Pendulum-v1"):
        load_entry("Hopper-v4", tiny_config)


def test_project_config_builds_valid_models():
    """Every shipped entry builds; MuJoCo entries need the mujoco extra, which Python 3.10's test extras leave out."""
    entries = yaml.safe_load(DEFAULT_HYPERPARAMS.read_text())
    assert "BipedalWalker-v3" in entries
    for env_id, entry in entries.items():
        if needs_missing_mujoco(env_id):
            continue
        kwargs = to_hmfp_kwargs(entry)
        assert "n_timesteps" not in kwargs and "normalize" not in kwargs
        HMFP(entry.get("policy", "MlpPolicy"), env_id, **kwargs)
        normalize_kwargs(entry)


def test_schedule_strings_become_schedules(tiny_config):
    kwargs = to_hmfp_kwargs(load_entry("Pendulum-v1", tiny_config))
    assert kwargs["learning_rate"](0.5) == pytest.approx(5e-4)


@pytest.mark.parametrize(
    "args, message",
    [
        (["-n", "-5"], "-n/--n-timesteps must be a positive number, got -5"),
        (["--save-freq", "0"], "--save-freq must be a positive number, got 0"),
        (["--eval-freq", "0"], "--eval-freq must be a positive number, got 0"),
        (["--eval-episodes", "0"], "--eval-episodes must be a positive number"),
        (["--eval-envs", "0"], "--eval-envs must be a positive number, got 0"),
        (["--env", "BipedalWalker-v9"], "unknown --env 'BipedalWalker-v9' (did you mean"),
        (["--env", "Pendulum-v1", "--hyperparams", "BAD_YML"], "bad.yml, line 3 is not valid YAML"),
        (["--env", "Pendulum-v1", "--hyperparams", "missing.yml"], "cannot read the config file missing.yml"),
        (["--env", "Swimmer-v5"], "hmfp.yml has no entry for 'Swimmer-v5'"),
    ],
)
def test_bad_input_gets_one_line_and_trains_nothing(args, message, tmp_path):
    bad_yml = tmp_path / "bad.yml"
    bad_yml.write_text("Pendulum-v1:\n  n_steps: 64\n   gamma: 0.9\n")
    args = [str(bad_yml) if arg == "BAD_YML" else arg for arg in args]
    with pytest.raises(SystemExit, match=message.replace("(", r"\(")):
        main([*args, "--output", str(tmp_path / "run")])
    assert not (tmp_path / "run").exists()


COMMON = dict(env_id="Pendulum-v1", eval_freq=256, eval_episodes=1, final_eval_episodes=1, save_freq=128, progress_bar=False)


def test_a_fresh_run_into_a_folder_that_holds_one_is_refused_unless_overwritten(tmp_path, tiny_config):
    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=256, **COMMON)
    with pytest.raises(SystemExit, match="holds a run already .*--resume.*--overwrite"):
        main(["--env", "Pendulum-v1", "--hyperparams", str(tiny_config), "-n", "256", "--output", str(output)])
    (output / "checkpoints" / "stale_marker").write_text("from the old run")
    summary = train_walker(output, hyperparams=tiny_config, n_timesteps=256, overwrite=True, **COMMON)
    assert summary["timesteps"] == 256 and not (output / "checkpoints" / "stale_marker").exists()


def test_resume_keeps_history_time_and_the_best_model_and_prunes_checkpoints(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=512, keep_checkpoints=2, **COMMON)
    checkpoints = output / "checkpoints"
    assert sorted(p.name for p in checkpoints.glob("*.json")) == ["hmfp_384_steps.json", "hmfp_512_steps.json"]
    assert not list(checkpoints.glob("hmfp_256_*"))  # older checkpoints are deleted, all their files
    # The newest checkpoint cut short by a kill: its model half written, its manifest never written.
    (checkpoints / "hmfp_512_steps.json").unlink()
    model = checkpoints / "hmfp_512_steps.zip"
    model.write_bytes(model.read_bytes()[: model.stat().st_size // 2])
    manifest = checkpoints / "hmfp_384_steps.json"
    before = json.loads(manifest.read_text())
    manifest.write_text(json.dumps(dict(before, train_seconds=before["train_seconds"] + 1000)))  # earlier pieces' time
    history_before = np.load(output / "eval" / "evaluations.npz")["timesteps"].tolist()

    summary = train_walker(output, hyperparams=tiny_config, n_timesteps=768, resume=True, keep_checkpoints=2, **COMMON)
    out = capsys.readouterr().out
    assert f"skipping the incomplete checkpoint {model}" in out and "Resuming from" in out and "hmfp_384_steps.zip" in out
    assert summary["timesteps"] == 768
    assert summary["train_seconds"] >= 1000  # summed over the pieces
    history = np.load(output / "eval" / "evaluations.npz")["timesteps"].tolist()
    assert history[: len([t for t in history_before if t <= 384])] == [t for t in history_before if t <= 384]
    assert history[-1] > 384 and history == sorted(history)  # the resumed piece evaluates on after the old ones
    # Each manifest of the resumed piece names its own checkpoint (not the one the run resumed from), so that a
    # second resume finds every file it lists.
    for path in checkpoints.glob("*.json"):
        manifest = json.loads(path.read_text())
        assert path.name == f"hmfp_{manifest['timesteps']}_steps.json"
        assert all((checkpoints / name).exists() for name in manifest["files"])
    summary = train_walker(output, hyperparams=tiny_config, n_timesteps=1024, resume=True, keep_checkpoints=2, **COMMON)
    assert summary["timesteps"] == 1024 and "hmfp_768_steps.zip" in capsys.readouterr().out


def test_resume_without_a_complete_checkpoint_does_not_start_over_the_old_run(tmp_path, tiny_config):
    from sb3_hmfp.checks import UsageError

    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=256, **COMMON)
    for manifest in (output / "checkpoints").glob("*.json"):
        manifest.unlink()  # every checkpoint cut short: no manifest, and a model zip cut in half
    for model in (output / "checkpoints").glob("hmfp_*_steps.zip"):
        model.write_bytes(model.read_bytes()[: model.stat().st_size // 2])
    with pytest.raises(UsageError, match="holds a run but no complete checkpoint to resume from: --overwrite"):
        train_walker(output, hyperparams=tiny_config, n_timesteps=512, resume=True, **COMMON)
    assert (output / "hmfp_Pendulum-v1.zip").exists() and list((output / "checkpoints").iterdir())  # all kept


def test_resume_with_a_changed_config_entry_is_refused_and_changes_nothing(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=256, **COMMON)
    (output / "summary.json").unlink()  # stopped before its end: a checkpoint at 256 steps to go on from
    entries = yaml.safe_load(tiny_config.read_text())
    entries["Pendulum-v1"]["learning_starts"] = 100  # the entry changed since the run started
    tiny_config.write_text(yaml.safe_dump(entries))
    before = sorted(p.name for p in (output / "checkpoints").iterdir())
    with pytest.raises(SystemExit, match=r"^error: .* was trained with another hmfp config .*changed: learning_starts"):
        main(["--env", "Pendulum-v1", "--hyperparams", str(tiny_config), "-n", "512", "--output", str(output), "--resume"])
    assert sorted(p.name for p in (output / "checkpoints").iterdir()) == before


def test_resume_of_a_run_killed_while_writing_its_first_checkpoint_starts_afresh(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=128, keep_checkpoints=1, **COMMON)
    for name in ["summary.json", "hmfp_Pendulum-v1.zip", "checkpoints/hmfp_128_steps.json"]:
        (output / name).unlink()  # killed while writing the first checkpoint: its model cut short, no manifest
    model = output / "checkpoints" / "hmfp_128_steps.zip"
    model.write_bytes(model.read_bytes()[: model.stat().st_size // 2])
    (output / "checkpoints" / "hmfp_replay_buffer_128_steps.pkl").unlink()
    summary = train_walker(output, hyperparams=tiny_config, n_timesteps=256, resume=True, **COMMON)
    assert "starting afresh" in capsys.readouterr().out
    assert summary["timesteps"] == 256
    assert json.loads((output / "checkpoints" / "hmfp_256_steps.json").read_text())["timesteps"] == 256


def test_checkpoints_from_before_manifests_still_resume(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    train_walker(output, hyperparams=tiny_config, n_timesteps=256, **COMMON)
    for manifest in (output / "checkpoints").glob("*.json"):
        manifest.unlink()  # as SB3's CheckpointCallback alone wrote them
    summary = train_walker(output, hyperparams=tiny_config, n_timesteps=384, resume=True, **COMMON)
    out = capsys.readouterr().out
    assert "hmfp_256_steps.zip has no manifest" in out and "Resuming from" in out
    assert summary["timesteps"] == 384


def test_resumed_eval_callback_replaces_the_best_model_only_with_a_better_one(tmp_path):
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_hmfp.callbacks import RunEvalCallback

    log = tmp_path / "eval"
    log.mkdir()
    np.savez(
        log / "evaluations.npz",
        timesteps=np.array([100, 200, 300]),
        results=np.array([[-5.0], [7.0], [9.0]]),
        ep_lengths=np.array([[10], [10], [10]]),
    )
    callback = RunEvalCallback(make_vec_env("Pendulum-v1"), 1, 100, log_path=log)
    callback.restore(steps=250)
    assert callback.evaluations_timesteps == [100, 200]  # the evaluation after the checkpoint is redone
    assert callback.best_mean_reward == 9.0  # but the best model came from it: only a better model replaces it
    best = tmp_path / "best"
    best.mkdir()
    (best / "best.json").write_text(json.dumps({"timesteps": 300, "mean_return": 8.5}))
    callback = RunEvalCallback(make_vec_env("Pendulum-v1"), 1, 100, best_model_save_path=best, log_path=log)
    callback.restore(steps=250)
    assert callback.best_mean_reward == 8.5  # the kept best model's own record


@pytest.mark.slow
def test_main_job_killed_at_random_moments_always_resumes(tmp_path, tiny_config):
    output = tmp_path / "run"
    command = [
        sys.executable,
        "-m",
        "sb3_hmfp.walker",
        "--env",
        "Pendulum-v1",
        "--hyperparams",
        str(tiny_config),
        "-n",
        "1536",
        "--output",
        str(output),
        "--eval-freq",
        "256",
        "--eval-episodes",
        "1",
        "--final-eval-episodes",
        "1",
        "--save-freq",
        "128",
        "--no-progress-bar",
        "--resume",
    ]
    rng = random.Random(0)
    steps_seen = []
    for _ in range(6):
        process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(rng.uniform(2.0, 7.0))
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
        _, err = process.communicate()
        assert process.returncode in (0, -signal.SIGKILL), err[-2000:]  # a resume never fails
        manifests = sorted(int(p.name.split("_")[1]) for p in (output / "checkpoints").glob("*.json"))
        steps_seen.append(manifests[-1] if manifests else 0)
    assert steps_seen == sorted(steps_seen)  # never lost more than the work since the last complete checkpoint
    finished = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert finished.returncode == 0, finished.stderr[-2000:]
    assert json.loads((output / "summary.json").read_text())["timesteps"] == 1536


def test_resuming_a_finished_run_changes_nothing(tmp_path, tiny_config, capsys):
    output = tmp_path / "run"
    common = dict(env_id="Pendulum-v1", hyperparams=tiny_config, eval_freq=256, eval_episodes=1, save_freq=256)
    summary = train_walker(output, final_eval_episodes=2, progress_bar=False, **common)
    files = {path: path.read_bytes() for path in [output / "summary.json", output / "hmfp_Pendulum-v1.zip"]}
    again = train_walker(output, final_eval_episodes=2, progress_bar=False, resume=True, **common)
    assert "is finished (512 steps of 512): nothing to resume" in capsys.readouterr().out
    assert again == summary
    assert all(path.read_bytes() == content for path, content in files.items())  # neither retrained nor rewritten


def test_each_evaluation_is_made_before_the_checkpoint_of_its_step(tmp_path, tiny_config, monkeypatch):
    # A kill between the two then resumes from the checkpoint before and makes the evaluation again; in the other
    # order, the resumed run would go on from the new checkpoint, and that evaluation would be missing for good.
    import sb3_hmfp.callbacks as callbacks

    seen = []
    on_step = callbacks.RunCheckpointCallback._on_step

    def recording(self):
        if self.n_calls % self.save_freq == 0:
            evaluations = tmp_path / "run" / "eval" / "evaluations.npz"
            seen.append((self.num_timesteps, list(np.load(evaluations)["timesteps"]) if evaluations.exists() else []))
        return on_step(self)

    monkeypatch.setattr(callbacks.RunCheckpointCallback, "_on_step", recording)
    common = dict(env_id="Pendulum-v1", hyperparams=tiny_config, eval_episodes=1, final_eval_episodes=1)
    train_walker(tmp_path / "run", eval_freq=256, save_freq=256, progress_bar=False, **common)
    assert seen == [(256, [256]), (512, [256, 512])]


def test_ctrl_c_says_how_to_resume_in_one_line(tmp_path, tiny_config, monkeypatch, capsys):
    import sb3_hmfp.walker as walker

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(walker, "train_walker", interrupted)
    with pytest.raises(SystemExit) as stopped:
        main(["--env", "Pendulum-v1", "--hyperparams", str(tiny_config), "--output", str(tmp_path / "run")])
    assert (
        str(stopped.value)
        == f"interrupted: rerun with --resume to continue {tmp_path / 'run'} from its newest complete checkpoint"
    )


def test_the_install_guide_names_the_model_file_the_main_job_writes():
    from sb3_hmfp.walker import model_name

    guide = (pathlib.Path(__file__).parent.parent / "docs" / "guide" / "install.md").read_text()
    assert f"runs/walker/{model_name('BipedalWalker-v3')}.zip" in guide
