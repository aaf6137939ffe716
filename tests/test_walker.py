"""The main job (``python -m sb3_hmfp.walker``) and the config reader, on a cheap environment."""

import json

import pytest
import yaml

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
    ]:
        assert (output / name).exists(), name
    model = HMFP.load(output / "hmfp_Pendulum-v1.zip")
    assert model.policy.qf_arch == [32]

    summary = train_walker(output, n_timesteps=768, resume=True, **common)
    assert "Resuming from" in capsys.readouterr().out
    assert summary["timesteps"] == 768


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
    entries = yaml.safe_load(DEFAULT_HYPERPARAMS.read_text())
    assert "BipedalWalker-v3" in entries
    for env_id, entry in entries.items():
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
        (["--env", "BipedalWalker-v9"], "unknown --env 'BipedalWalker-v9' (did you mean"),
    ],
)
def test_bad_input_gets_one_line_and_trains_nothing(args, message, tmp_path):
    with pytest.raises(SystemExit, match=message.replace("(", r"\(")):
        main([*args, "--output", str(tmp_path / "run")])
    assert not (tmp_path / "run").exists()
