"""rl-zoo integration: train/enjoy commands, sweeps on file and PostgreSQL storages, bad input."""

import os
import pathlib
import random
import re
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import optuna
import pytest
import yaml
from optuna.trial import TrialState
from postgres import postgres_server

from sb3_hmfp import HMFP
from sb3_hmfp.enjoy import main as enjoy_main
from sb3_hmfp.record_video import main as record_main
from sb3_hmfp.train import main as train_main
from sb3_hmfp.zoo.cli import config_entry_name, hide_password

TINY_TRAIN = [
    "--algo",
    "hmfp",
    "--env",
    "Pendulum-v1",
    "-n",
    "1024",
    "-f",
    "logs",
    "--seed",
    "0",
    "-params",
    "n_steps:256",
    "n_off_policy_updates:8",
    "learning_starts:0",
    "normalize:True",
]
SWEEP = [
    sys.executable,
    "-m",
    "sb3_hmfp.train",
    "--algo",
    "hmfp",
    "--env",
    "Pendulum-v1",
    "-n",
    "512",
    "-f",
    "logs",
    "-optimize",
    "--n-evaluations",
    "1",
    "--eval-episodes",
    "1",
    "--pruner",
    "none",
    "--sampler",
    "random",
    "--n-startup-trials",
    "0",
    "-params",
    "n_envs:1",
    "--verbose",
    "0",
]


def complete_trials(storage, study_name: str) -> list[optuna.trial.FrozenTrial]:
    if isinstance(storage, str) and storage.endswith(".log"):
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    study = optuna.load_study(study_name=study_name, storage=storage)
    return study.get_trials(states=[TrialState.COMPLETE])


def test_train_writes_rl_zoo_layout_enjoy_evaluates_and_i_continues(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    train_main(TINY_TRAIN + ["--save-replay-buffer", "--eval-freq", "512", "--eval-episodes", "1"])
    run = tmp_path / "logs" / "hmfp" / "Pendulum-v1_1"
    for name in [
        "Pendulum-v1.zip",
        "Pendulum-v1/config.yml",
        "Pendulum-v1/args.yml",
        "Pendulum-v1/vecnormalize.pkl",
        "0.monitor.csv",
        "replay_buffer.pkl",
        "evaluations.npz",
    ]:
        assert (run / name).exists(), name
    config = dict(yaml.load((run / "Pendulum-v1" / "config.yml").read_text(), Loader=yaml.UnsafeLoader))
    assert config["n_off_policy_updates"] == 8 and config["critic_learning_rate"] == 2e-3  # from hyperparams/hmfp.yml
    first = HMFP.load(run / "Pendulum-v1.zip")

    capsys.readouterr()
    enjoy_main(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", "logs", "--exp-id", "1", "--no-render", "-n", "400"])
    assert "Mean reward:" in capsys.readouterr().out

    record_main(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", "logs", "--exp-id", "1", "-n", "50", "-o", "video"])
    assert list((tmp_path / "video").glob("*.mp4")), "a headless video of the trained agent"
    plot = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.plots.plot_train", "-a", "hmfp", "-e", "Pendulum-v1", "-f", "logs/"],
        env=dict(os.environ, MPLBACKEND="Agg"),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert plot.returncode == 0, plot.stderr[-2000:]

    train_main(TINY_TRAIN + ["-i", str(run / "Pendulum-v1.zip")])
    assert "Loading replay buffer" in capsys.readouterr().out
    continued = HMFP.load(tmp_path / "logs" / "hmfp" / "Pendulum-v1_2" / "Pendulum-v1.zip")
    assert continued._n_critic_updates > first._n_critic_updates


def test_train_killed_at_a_checkpoint_resumes_from_it_to_its_budget_and_then_is_finished(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    command = [a if a != "1024" else "4096" for a in TINY_TRAIN] + ["--save-freq", "1024", "--eval-freq", "1024"]
    command += ["--eval-episodes", "1", "--save-replay-buffer"]
    run = tmp_path / "logs" / "hmfp" / "Pendulum-v1_1"
    process = subprocess.Popen([sys.executable, "-m", "sb3_hmfp.train", *command], stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (run / "rl_model_2048_steps.json").exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    process.kill()
    assert process.wait() != 0 and not (run / "Pendulum-v1.zip").exists(), "killed before the end"
    checkpoint = sorted(int(path.name.split("_")[2]) for path in run.glob("rl_model_*_steps.json"))[-1]
    # The run layer's checkpoint: model, replay buffer and statistics, marked complete by its manifest.
    for name in ["rl_model_{}_steps.zip", "rl_model_replay_buffer_{}_steps.pkl", "rl_model_vecnormalize_{}_steps.pkl"]:
        assert (run / name.format(checkpoint)).exists(), name
    episodes_before = len((run / "0.monitor.csv").read_text().splitlines())

    capsys.readouterr()
    train_main([*command, "--resume"])
    resumed = f"Resuming from logs/hmfp/Pendulum-v1_1/rl_model_{checkpoint}_steps.zip ({checkpoint} steps of 4096)"
    assert resumed in capsys.readouterr().out
    assert not (tmp_path / "logs" / "hmfp" / "Pendulum-v1_2").exists(), "the same run goes on"
    model = HMFP.load(run / "Pendulum-v1.zip")
    assert model.num_timesteps == 4096
    # Its replay buffer went on from the checkpoint's, rather than starting empty: every step of the 4 envs is in it.
    model.load_replay_buffer(run / "replay_buffer.pkl")
    assert model.replay_buffer.size() * model.n_envs == 4096
    with np.load(run / "evaluations.npz") as history:
        assert history["timesteps"].tolist() == [1024, 2048, 3072, 4096], "the evaluations before the kill kept"
    lines = (run / "0.monitor.csv").read_text().splitlines()
    assert len(lines) > episodes_before, "the monitor file goes on"
    assert sum(line.startswith("#") for line in lines) == 1, "one monitor file, appended to"

    # rl-zoo's every checkpoint model (enjoy --load-checkpoint), the replay buffers of the newest 2 only.
    assert sorted(path.name for path in run.glob("rl_model_[0-9]*_steps.*")) == [
        "rl_model_1024_steps.zip", "rl_model_2048_steps.zip", "rl_model_3072_steps.json", "rl_model_3072_steps.zip",
        "rl_model_4096_steps.json", "rl_model_4096_steps.zip",
    ]  # fmt: skip
    assert sorted(path.name for path in run.glob("rl_model_replay_buffer_*")) == [
        "rl_model_replay_buffer_3072_steps.pkl", "rl_model_replay_buffer_4096_steps.pkl"
    ]  # fmt: skip

    finished = (run / "Pendulum-v1.zip").stat().st_mtime_ns
    train_main([*command, "--resume"])
    assert "is finished: nothing to resume" in capsys.readouterr().out
    assert (run / "Pendulum-v1.zip").stat().st_mtime_ns == finished


def test_train_resume_refuses_a_changed_config_and_a_run_without_checkpoints(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    run = tmp_path / "logs" / "hmfp" / "Pendulum-v1_1"
    with pytest.raises(SystemExit, match="no hmfp run of Pendulum-v1 in logs/hmfp to continue"):
        train_main([*TINY_TRAIN, "--resume"])
    train_main([*TINY_TRAIN, "--save-freq", "1024"])
    (run / "Pendulum-v1.zip").unlink()  # as if killed after its checkpoint
    config = (run / "Pendulum-v1" / "config.yml").read_text()
    with pytest.raises(SystemExit, match=r"trained with another config \(changed: n_off_policy_updates\)"):
        train_main([*TINY_TRAIN[:-3], "n_off_policy_updates:16", "learning_starts:0", "normalize:True", "--resume"])
    assert (run / "Pendulum-v1" / "config.yml").read_text() == config, "nothing of the run rewritten"
    for path in run.glob("rl_model_*"):
        path.unlink()
    with pytest.raises(SystemExit, match="holds no complete checkpoint to continue from"):
        train_main([*TINY_TRAIN, "--resume"])


def test_ppo_still_runs_with_rl_zoo_config(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    train_main(["--algo", "ppo", "--env", "Pendulum-v1", "-n", "256", "-f", "logs", "-params", "n_steps:64", "n_envs:1"])
    assert (tmp_path / "logs" / "ppo" / "Pendulum-v1_1" / "Pendulum-v1.zip").exists()


def test_train_evaluates_on_the_env_kwargs_of_its_entry(tmp_path, monkeypatch):
    """rl-zoo's own train gives its evaluation envs the command line's env_kwargs only, not the entry's."""
    import inspect

    import numpy as np
    from rl_zoo3.exp_manager import ExperimentManager

    from sb3_hmfp.config import DEFAULT_HYPERPARAMS

    if "env_kwargs" not in inspect.getsource(ExperimentManager._preprocess_hyperparams):
        pytest.skip("this rl-zoo reads env_kwargs from its command line only, not from an entry")
    monkeypatch.chdir(tmp_path)
    entries = yaml.safe_load(DEFAULT_HYPERPARAMS.read_text())
    entries["Pendulum-v1"]["env_kwargs"] = {"max_episode_steps": 50}
    (tmp_path / "hmfp.yml").write_text(yaml.safe_dump(entries))
    train_main(TINY_TRAIN + ["-conf", "hmfp.yml", "--eval-freq", "512", "--eval-episodes", "2"])
    lengths = np.load(tmp_path / "logs" / "hmfp" / "Pendulum-v1_1" / "evaluations.npz")["ep_lengths"]
    assert lengths.shape == (2, 2) and (lengths == 50).all()  # Pendulum's own episodes last 200 steps


def test_train_starts_a_new_runs_statistics_afresh_whatever_the_working_directory_holds(tmp_path, monkeypatch):
    """Without a trained agent, rl-zoo's own train loads <env>/vecnormalize.pkl from the working directory."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "Pendulum-v1").mkdir()
    (tmp_path / "Pendulum-v1" / "vecnormalize.pkl").write_bytes(b"another run's statistics")
    train_main(TINY_TRAIN)
    assert (tmp_path / "logs" / "hmfp" / "Pendulum-v1_1" / "Pendulum-v1" / "vecnormalize.pkl").exists()


def test_train_takes_the_earlier_versions_entry_for_an_env_without_its_own_and_says_so(tmp_path, monkeypatch, capsys):
    """As the benchmark does: rl-zoo names its MuJoCo entries for the v4 envs, and its own train refuses v5."""
    monkeypatch.chdir(tmp_path)
    entry = {"n_timesteps": 1000, "policy": "MlpPolicy", "n_envs": 1, "n_steps": 64, "gamma": 0.5}
    (tmp_path / "ppo.yml").write_text(yaml.safe_dump({"Pendulum-v0": entry, "Pendulum-v2": dict(entry, gamma=0.9)}))
    train_main(["--algo", "ppo", "--env", "Pendulum-v1", "-n", "128", "-f", "logs", "-conf", "ppo.yml"])
    assert "ppo.yml has no Pendulum-v1 entry: ppo trains with its Pendulum-v0 entry, unchanged" in capsys.readouterr().out
    saved = yaml.unsafe_load((tmp_path / "logs" / "ppo" / "Pendulum-v1_1" / "Pendulum-v1" / "config.yml").read_text())
    assert dict(saved)["gamma"] == 0.5


def test_tiny_sweep_without_storage_keeps_its_trials_in_a_journal_file(tmp_path):
    subprocess.run(SWEEP + ["--n-trials", "2"], cwd=tmp_path, check=True, capture_output=True, timeout=300)
    journal = tmp_path / "logs" / "optuna" / "hmfp_Pendulum-v1.log"
    assert journal.exists()
    trials = complete_trials(str(journal), "hmfp_Pendulum-v1")
    assert len(trials) == 2 and all("n_off_policy_updates" in t.params for t in trials)


def _two_workers(tmp_path: pathlib.Path, storage: str, study: str) -> str:
    """Run two sweep workers on one study at the same time; return everything they printed."""
    command = SWEEP + ["--storage", storage, "--study-name", study, "--n-trials", "2"]
    workers = [subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    printed = ""
    for worker in workers:
        out, err = worker.communicate(timeout=300)
        assert worker.returncode == 0, err.decode()[-2000:]
        printed += out.decode() + err.decode()
    return printed


@pytest.mark.slow
def test_two_workers_share_one_study_on_a_journal_file(tmp_path):
    storage = str(tmp_path / "study.log")
    _two_workers(tmp_path, storage, "shared")
    trials = complete_trials(storage, "shared")
    assert sorted(t.number for t in trials) == [0, 1, 2, 3]


@pytest.mark.slow
def test_two_workers_share_one_study_on_postgresql(tmp_path):
    with postgres_server() as url:
        url = url.replace("postgres@", "postgres:pw-SECRET@")  # the server trusts loopback: any password works
        printed = _two_workers(tmp_path, url, "shared-pg")
        trials = complete_trials(url, "shared-pg")
        assert sorted(t.number for t in trials) == [0, 1, 2, 3]
        assert len({t._trial_id for t in trials}) == 4
        # The password is never echoed: not on the console, not in the study, not in any file written.
        study = optuna.load_study(study_name="shared-pg", storage=url)
        assert "pw-SECRET" not in printed + str(study.user_attrs) + str([t.user_attrs for t in trials])
        for path in tmp_path.rglob("*"):
            if path.is_file():
                assert b"pw-SECRET" not in path.read_bytes(), path


@pytest.mark.slow
def test_killed_sweep_keeps_its_trials_and_goes_on(tmp_path):
    storage = str(tmp_path / "study.log")
    command = SWEEP + ["--storage", storage, "--study-name", "resumed", "--seed", "3"]
    worker = subprocess.Popen(
        command + ["--n-trials", "100"], cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:  # kill it in the middle of a trial, after at least one complete trial
        if (
            os.path.exists(storage)
            and complete_trials(storage, "resumed")
            and trials_in(storage, "resumed", TrialState.RUNNING)
        ):
            break
        time.sleep(0.2)
    worker.send_signal(signal.SIGKILL)
    worker.wait()
    done = len(complete_trials(storage, "resumed"))
    killed = [t.number for t in trials_in(storage, "resumed", TrialState.RUNNING)]
    assert done >= 1 and killed
    restarted = subprocess.run(
        command + ["--max-total-trials", str(done + 2)], cwd=tmp_path, check=True, capture_output=True, text=True, timeout=300
    )
    assert f"Marked as failed the trials {killed}" in restarted.stdout
    # The dead worker's trial is failed, so it no longer counts: --max-total-trials gives that many complete trials.
    assert [t.number for t in trials_in(storage, "resumed", TrialState.FAIL)] == killed
    assert not trials_in(storage, "resumed", TrialState.RUNNING)
    complete = complete_trials(storage, "resumed")
    assert len(complete) == done + 2
    # The restarted worker, with the same --seed, did not draw its predecessor's configurations again.
    configurations = [tuple(sorted(t.params.items())) for t in complete]
    assert len(set(configurations)) == len(configurations)


@pytest.mark.slow
def test_sweep_killed_at_random_moments_always_goes_on(tmp_path):
    storage = str(tmp_path / "study.log")
    wanted = 12
    command = SWEEP + ["--storage", storage, "--study-name", "killed", "--seed", "5", "--max-total-trials", str(wanted)]
    rng = random.Random(1)
    complete_after_each_kill = []
    for kill in range(5):
        worker = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if kill % 2 == 0:  # inside a trial: once one runs, a random moment later
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and worker.poll() is None:
                if os.path.exists(storage) and trials_in(storage, "killed", TrialState.RUNNING):
                    break
                time.sleep(0.1)
            time.sleep(rng.uniform(0.0, 1.0))
        else:  # anywhere: at start-up, between trials, while the journal is written
            time.sleep(rng.uniform(2.0, 7.0))
        worker.send_signal(signal.SIGKILL)
        _, err = worker.communicate()
        assert worker.returncode in (0, -signal.SIGKILL), err[-2000:]  # a restarted worker never fails
        complete_after_each_kill.append(len(complete_trials(storage, "killed")) if os.path.exists(storage) else 0)
    assert complete_after_each_kill == sorted(complete_after_each_kill)  # complete trials are never lost
    finished = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr[-2000:]
    complete = complete_trials(storage, "killed")
    assert len(complete) == wanted  # --max-total-trials counts complete trials, whatever the kills left behind
    assert not trials_in(storage, "killed", TrialState.RUNNING)
    assert trials_in(storage, "killed", TrialState.FAIL)  # some kill did land inside a trial, which was failed
    configurations = [tuple(sorted(t.params.items())) for t in complete]
    assert len(set(configurations)) == len(configurations)  # no restarted worker repeated a completed configuration


def test_dead_workers_trials_are_failed_and_live_ones_kept(tmp_path):
    from sb3_hmfp.zoo import sweeps

    journal = str(tmp_path / "study.log")
    study = optuna.create_study(
        study_name="s", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(journal))
    )
    dead, alive, untagged = study.ask(), study.ask(), study.ask()
    dead.set_user_attr(sweeps.WORKER_ATTR, f"{socket.gethostname()}_999999999")  # no such process
    other = "another-host_1234"  # a live worker elsewhere: its liveness file is fresh
    alive.set_user_attr(sweeps.WORKER_ATTR, other)
    sweeps.liveness_folder(journal).mkdir()
    (sweeps.liveness_folder(journal) / sweeps.worker_id()).touch()
    (sweeps.liveness_folder(journal) / other).touch()
    # The untagged one may be the live worker's, an instant before it tags it: it waits for its grace period.
    assert sweeps.fail_dead_workers_trials(journal, "s") == [dead.number]
    assert sweeps.fail_dead_workers_trials(journal, "s", grace_seconds=0) == [untagged.number]
    assert [t.number for t in trials_in(journal, "s", TrialState.RUNNING)] == [alive.number]


def test_an_untagged_trial_is_failed_at_once_when_no_other_worker_is_alive(tmp_path):
    from sb3_hmfp.zoo import sweeps

    journal = str(tmp_path / "study.log")
    study = optuna.create_study(
        study_name="s", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(journal))
    )
    untagged = study.ask()  # its worker was killed between creating the trial and tagging it
    folder = sweeps.liveness_folder(journal)
    folder.mkdir()
    (folder / sweeps.worker_id()).touch()  # this worker, starting
    stale = folder / "another-host_1234"  # a worker elsewhere that stopped touching its file
    stale.touch()
    os.utime(stale, (time.time() - 10 * sweeps.LIVENESS_SECONDS,) * 2)
    assert sweeps.fail_dead_workers_trials(journal, "s") == [untagged.number]
    assert not trials_in(journal, "s", TrialState.RUNNING)


def trials_in(storage: str, study_name: str, state) -> list:
    journal = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage))
    return optuna.load_study(study_name=study_name, storage=journal).get_trials(states=[state])


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sb3_hmfp.train", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--algo", "hmpf", "--env", "Pendulum-v1"], "unknown --algo 'hmpf' (did you mean 'hmfp'"),
        (["--algo", "hmfp", "--env", "Pendulum-v2"], "unknown --env 'Pendulum-v2' (did you mean 'Pendulum-v1'"),
        (["--algo", "hmfp", "--env", "Swimmer-v5"], "hmfp.yml has no entry for 'Swimmer-v5'; its entries are: "),
        (
            ["--algo", "hmfp", "--env", "Pendulum-v1", "-params", "n_offpolicy_updates:3"],
            "HMFP takes no hyperparameter 'n_offpolicy_updates' (did you mean 'n_off_policy_updates'",
        ),
        (["--algo", "hmfp", "--env", "Pendulum-v1", "-optimize", "--storage", "postgres//nohost"], "is not a storage URL"),
        (
            ["--algo", "hmfp", "--env", "Pendulum-v1", "-optimize", "--storage", "postgresql://user:s3cret@127.0.0.1:1/db"],
            "--storage postgresql://user:***@127.0.0.1:1/db: cannot reach the database",
        ),
        (
            [
                "--algo",
                "hmfp",
                "--env",
                "Pendulum-v1",
                "-optimize",
                "--storage",
                "postgresql://user@127.0.0.1:1/db?password=s3cret",
            ],
            "--storage postgresql://user@127.0.0.1:1/db?password=***: cannot reach the database",
        ),
        (["--algo", "hmfp", "--env", "Pendulum-v1", "-n", "-5"], "-n/--n-timesteps must be a positive number, got -5"),
        (
            ["--algo", "hmfp", "--env", "Pendulum-v1", "-params", "n_steps:abc"],
            "-params 'n_steps:abc': 'abc' is not a value rl-zoo can read (NameError)",
        ),
        (
            ["--algo", "hmfp", "--env", "Pendulum-v1", "-i", "missing.zip"],
            "-i/--trained-agent missing.zip: no such model file",
        ),
        (["--algo", "hmfp", "--env", "Pendulum-v1", "-optimize", "--n-trials", "0"], "--n-trials must be a positive number"),
    ],
    ids=[
        "algo",
        "env",
        "config-entry",
        "hyperparameter",
        "malformed-storage",
        "unreachable-database",
        "password-in-query",
        "budget",
        "params-value",
        "trained-agent",
        "trials",
    ],
)
def test_bad_input_gets_one_clear_line(args, message):
    result = run_cli(*args)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr[-2000:]
    assert "s3cret" not in result.stderr + result.stdout


def test_password_moves_to_the_environment_only_for_postgresql(monkeypatch):
    from sb3_hmfp.zoo.cli import move_password_to_environment

    monkeypatch.setenv("PGPASSWORD", "restored after the test")
    monkeypatch.delenv("PGPASSWORD")
    assert move_password_to_environment("logs/optuna/study.log") == "logs/optuna/study.log"
    assert move_password_to_environment("sqlite:///study.db") == "sqlite:///study.db"
    assert "PGPASSWORD" not in os.environ
    # The driver is named (psycopg 3, which the zoo extra installs), whatever SQLAlchemy's default for postgresql://.
    assert move_password_to_environment("postgresql://me:pw@db:5432/optuna") == "postgresql+psycopg://me@db:5432/optuna"
    assert os.environ["PGPASSWORD"] == "pw"
    assert move_password_to_environment("postgresql://me@db/optuna?password=qpw&sslmode=require") == (
        "postgresql+psycopg://me@db/optuna?sslmode=require"
    )
    assert os.environ["PGPASSWORD"] == "qpw"


def test_a_storage_password_is_not_written_to_args_yml_without_a_sweep(tmp_path, monkeypatch):
    from sb3_hmfp.zoo.cli import prepare_train_args

    monkeypatch.delenv("PGPASSWORD", raising=False)
    argv = prepare_train_args(["--algo", "hmfp", "--env", "Pendulum-v1", "--storage", "postgresql://me:s3cret@db/optuna"])
    assert not any("s3cret" in arg for arg in argv)
    assert os.environ["PGPASSWORD"] == "s3cret"
    monkeypatch.delenv("PGPASSWORD")


def test_hide_password():
    assert hide_password("postgresql://me:pw@db.example:5432/optuna") == "postgresql://me:***@db.example:5432/optuna"
    assert hide_password("postgresql://me@db:5432/optuna?password=pw&sslmode=require") == (
        "postgresql://me@db:5432/optuna?password=***&sslmode=require"
    )
    assert hide_password("sqlite:///study.db") == "sqlite:///study.db"


def _create_schema(url: str, start: float) -> None:
    from sb3_hmfp.zoo.cli import ensure_rdb_schema

    time.sleep(max(start - time.monotonic(), 0))  # all workers hit the empty database at the same moment
    ensure_rdb_schema(url)


@pytest.mark.slow
def test_workers_racing_to_create_the_schema_all_succeed():
    import concurrent.futures
    import multiprocessing

    with postgres_server() as url:
        start = time.monotonic() + 3
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(4, mp_context=context) as pool:
            for future in [pool.submit(_create_schema, url, start) for _ in range(4)]:
                future.result()
        assert optuna.get_all_study_summaries(storage=url) == []


def test_hmfp_learning_rates_take_rl_zoo_linear_schedules():
    from sb3_hmfp.zoo.experiment import ZooExperiment

    hyperparams = ZooExperiment._preprocess_schedules(
        {"learning_rate": "lin_3e-4", "actor_learning_rate": "lin_1e-4", "critic_learning_rate": 1e-3}
    )
    assert hyperparams["learning_rate"](0.5) == pytest.approx(1.5e-4)
    assert hyperparams["actor_learning_rate"](0.5) == pytest.approx(5e-5)
    assert hyperparams["critic_learning_rate"] == 1e-3
    model = HMFP("MlpPolicy", "Pendulum-v1", n_steps=64, **hyperparams)
    assert model.actor_lr_schedule(0.25) == pytest.approx(2.5e-5)
    with pytest.raises(ValueError, match="actor_learning_rate: 'exp_1e-4'"):
        ZooExperiment._preprocess_schedules({"actor_learning_rate": "exp_1e-4"})


@pytest.mark.parametrize(
    "args, message",
    [
        (["--algo", "hmfp", "--env", "Pendulum-v1", "-n", "-1"], "-n/--n-timesteps must be a positive number, got -1"),
        (
            ["--algo", "hmfp", "--env", "Pendulum-v1", "-params", "learning_rate:float('nan')"],
            "learning_rate must be a finite number, got nan",
        ),
    ],
    ids=["budget-minus-one", "nan-learning-rate"],
)
def test_train_arguments_rl_zoo_would_fail_on_deep_inside_are_refused_in_one_line(args, message):
    from sb3_hmfp.checks import UsageError
    from sb3_hmfp.zoo.cli import prepare_train_args

    with pytest.raises(UsageError, match=re.escape(message)):
        prepare_train_args(args)


def test_train_refuses_dqn_on_a_continuous_env(tmp_path):
    from sb3_hmfp.checks import UsageError
    from sb3_hmfp.zoo.cli import prepare_train_args

    config = tmp_path / "dqn.yml"  # an entry for the env, so that the config check passes whatever rl-zoo ships
    config.write_text("Pendulum-v1:\n  n_timesteps: 1000\n  policy: 'MlpPolicy'\n")
    with pytest.raises(UsageError, match="--algo dqn needs a Discrete action space, but Pendulum-v1's is Box"):
        prepare_train_args(["--algo", "dqn", "--env", "Pendulum-v1", "-conf", str(config)])


def test_an_algorithm_for_the_other_kind_of_action_space_is_refused():
    from sb3_hmfp.checks import UsageError, check_algo_fits_env

    with pytest.raises(UsageError, match="--algo hmfp needs a continuous Box action space, but CartPole-v1's is Discrete"):
        check_algo_fits_env("--algo", "hmfp", "CartPole-v1")
    check_algo_fits_env("--algo", "ppo", "CartPole-v1")  # PPO takes both
    check_algo_fits_env("--algo", "sac", "Pendulum-v1")


def test_a_log_folder_that_is_a_file_and_a_run_that_does_not_exist_are_refused(tmp_path):
    from sb3_hmfp.checks import UsageError
    from sb3_hmfp.zoo.cli import prepare_enjoy_args, prepare_train_args

    a_file = tmp_path / "logs"
    a_file.write_text("")
    with pytest.raises(UsageError, match=f"-f/--log-folder {re.escape(str(a_file))} is a file, not a folder"):
        prepare_train_args(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(a_file)])
    with pytest.raises(UsageError, match="is a file, not a folder"):
        prepare_enjoy_args(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(a_file)])
    (tmp_path / "runs" / "hmfp" / "Pendulum-v1_1").mkdir(parents=True)
    with pytest.raises(UsageError, match=r"--exp-id 3: no run .*Pendulum-v1_3 \(runs there: Pendulum-v1_1\)"):
        prepare_enjoy_args(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(tmp_path / "runs"), "--exp-id", "3"])
    with pytest.raises(UsageError, match="no hmfp run for MountainCarContinuous-v0 in"):
        prepare_enjoy_args(["--algo", "hmfp", "--env", "MountainCarContinuous-v0", "-f", str(tmp_path / "runs")])
    prepare_enjoy_args(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(tmp_path / "runs"), "--exp-id", "1"])


def test_a_hyperparameter_hmfp_refuses_ends_train_in_one_line(tmp_path, capsys):
    from sb3_hmfp.train import main

    with pytest.raises(SystemExit) as stopped:
        main(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(tmp_path), "-n", "64", "-params", "n_steps:0"])
    assert str(stopped.value) == "error: HMFP: n_steps must be an integer >= 1, got n_steps=0"


def test_the_rl_zoo_commands_name_the_zoo_extra_when_it_is_missing(monkeypatch):
    import sys

    from sb3_hmfp import enjoy, record_video, train

    monkeypatch.setitem(sys.modules, "rl_zoo3", None)  # as on an install without the zoo extra
    for module, command in ((train, "train"), (enjoy, "enjoy"), (record_video, "record_video")):
        with pytest.raises(SystemExit) as stopped:
            module.main(["--algo", "hmfp", "--env", "Pendulum-v1"])
        assert str(stopped.value) == (
            f'error: python -m sb3_hmfp.{command} needs rl-zoo, which the zoo extra installs: pip install "sb3-hmfp[zoo]"'
        )


def test_ctrl_c_that_rl_zoo_swallows_still_ends_train_with_a_failure_status(tmp_path, monkeypatch):
    import signal

    import rl_zoo3.train

    from sb3_hmfp.train import main

    def rl_zoo_train():  # as rl-zoo's ExperimentManager does: Ctrl-C ends the learning or the sweep, quietly
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass

    monkeypatch.setattr(rl_zoo3.train, "train", rl_zoo_train)
    previous = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(SystemExit) as stopped:
            main(["--algo", "hmfp", "--env", "Pendulum-v1", "-f", str(tmp_path)])
    finally:
        signal.signal(signal.SIGINT, previous)
    assert str(stopped.value).startswith("interrupted: rl-zoo kept what was done")  # a message: exit status 1, not 0


def test_config_entry_name_takes_the_envs_own_then_the_newest_earlier_versions_then_the_default():
    entries = {"HalfCheetah-v3": {}, "HalfCheetah-v4": {}, "Hopper-v5": {}}
    assert config_entry_name(entries, "Hopper-v5") == "Hopper-v5"
    assert config_entry_name(entries, "HalfCheetah-v5", earlier_version=True) == "HalfCheetah-v4"
    assert config_entry_name(entries, "HalfCheetah-v5") is None  # rl-zoo's train looks up the env's own name
    assert config_entry_name(entries, "Hopper-v4", earlier_version=True) is None  # never a later version's
    assert config_entry_name({**entries, "default": {}}, "Ant-v5", earlier_version=True) == "default"
