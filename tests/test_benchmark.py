"""The benchmark command: a tiny benchmark, kill-and-resume, the report subcommand, bad input."""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import optuna
import pytest
from envs import needs_missing_mujoco

from sb3_hmfp import HMFP
from sb3_hmfp.benchmark.__main__ import main as benchmark_main
from sb3_hmfp.callbacks import WALKER_VELOCITY, EpisodeMetricsCallback
from sb3_hmfp.config import evaluation_seed
from sb3_hmfp.run import read_csv

TINY = [
    "--env",
    "Pendulum-v1",
    "--algos",
    "hmfp",
    "ppo",
    "--seeds",
    "0",
    "1",
    "--n-timesteps",
    "2048",
    "--eval-freq",
    "1024",
    "--eval-episodes",
    "1",
    "--final-eval-episodes",
    "2",
    "--refresh",
    "1",
]


def benchmark_command(*args: str) -> list[str]:
    """``python -m sb3_hmfp.benchmark ARGS`` as a subprocess command line."""
    return [sys.executable, "-m", "sb3_hmfp.benchmark", *args]


def newest_manifest(run: pathlib.Path) -> pathlib.Path | None:
    """The manifest of a benchmark run's newest checkpoint (None: none yet)."""
    manifests = list((run / "checkpoints").glob("*_steps.json"))
    return max(manifests, key=lambda path: int(path.name.rsplit("_", 2)[-2])) if manifests else None


def table_of(report: str) -> str:
    return "\n".join(line for line in report.splitlines() if line.startswith("|") or line.startswith("Speed ratios"))


@pytest.fixture(scope="module")
def tiny_benchmark(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bench") / "pendulum"
    benchmark_main([*TINY, "--n-jobs", "2", "--output", str(folder)])
    return folder


def test_tiny_benchmark_writes_results_table_and_figures(tiny_benchmark):
    for name in ["meta.json", "report.md", "summary.json", "returns.png", "episodes_hmfp.png", "episodes_ppo.png"]:
        assert (tiny_benchmark / name).exists(), name
    for run in ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]:
        result = json.loads((tiny_benchmark / run / "result.json").read_text())
        assert result["timesteps"] >= 2048 and len(result["final_returns"]) == 2
        assert result["steps_per_second"] > 0 and result["peak_memory_mb"] > 0
        # Wall-clock covers training and the evaluations and checkpoints around it.
        curve = np.genfromtxt(tiny_benchmark / run / "curve.csv", delimiter=",", names=True)
        assert np.all(curve["wall_seconds"] > curve["train_seconds"]) and np.all(np.diff(curve["wall_seconds"]) > 0)
        assert result["wall_seconds"] > max(result["train_seconds"], curve["wall_seconds"][-1])
        assert (tiny_benchmark / run / "curve.csv").exists() and (tiny_benchmark / run / "episodes.csv").exists()
    report = (tiny_benchmark / "report.md").read_text()
    assert "| hmfp | 2/2 |" in report and "| ppo | 2/2 |" in report and "hmfp/ppo =" in report
    meta = json.loads((tiny_benchmark / "meta.json").read_text())
    machine = meta["commands"][0]["machine"]
    assert machine["cores"] and machine["versions"]["stable-baselines3"] and "--n-jobs 2" in meta["commands"][0]["command"]
    assert machine["speed"]["env_steps_per_second"] > 0 and machine["speed"]["updates_per_second"] > 0
    assert "walker env steps/s" in report and "Speeds measured apart" not in report
    ppo = json.loads((tiny_benchmark / "ppo_seed0" / "result.json").read_text())
    hmfp = json.loads((tiny_benchmark / "hmfp_seed0" / "result.json").read_text())
    assert ppo["critic_loss_key"] == "train/value_loss" and hmfp["critic_loss_key"] == "train/critic_loss"


def test_best_evaluated_model_is_kept_and_evaluated_on_fresh_episodes(tiny_benchmark):
    for run in ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]:
        result = json.loads((tiny_benchmark / run / "result.json").read_text())
        curve = np.genfromtxt(tiny_benchmark / run / "curve.csv", delimiter=",", names=True)
        first_best = int(np.argmax(curve["mean_return"]))
        assert result["best_eval_timesteps"] == int(curve["timesteps"][first_best])
        assert result["best_eval_return"] == pytest.approx(curve["mean_return"][first_best])
        assert len(result["best_returns"]) == 2 and result["best_mean_return"] == pytest.approx(
            np.mean(result["best_returns"])
        )
        # best/ holds the model as it was at that evaluation, not the latest one.
        saved = HMFP.load(tiny_benchmark / run / "best" / "best_model.zip") if run.startswith("hmfp") else None
        if saved is not None:
            assert saved.num_timesteps == result["best_eval_timesteps"]
        assert (
            json.loads((tiny_benchmark / run / "best" / "best.json").read_text())["timesteps"] == result["best_eval_timesteps"]
        )
    summary = json.loads((tiny_benchmark / "summary.json").read_text())
    bests = [json.loads((tiny_benchmark / f"hmfp_seed{s}" / "result.json").read_text())["best_mean_return"] for s in [0, 1]]
    assert summary["algos"]["hmfp"]["best_model_iqm"] == pytest.approx(np.mean(bests))
    rows = {row["run"]: row for row in summary["runs"]}
    episodes = np.genfromtxt(tiny_benchmark / "hmfp_seed0" / "episodes.csv", delimiter=",", names=True)
    assert rows["hmfp_seed0"]["episodes"] == len(episodes)
    assert rows["hmfp_seed0"]["max_episode_reward"] == pytest.approx(np.max(episodes["reward"]))
    assert "| hmfp_seed0 |" in (tiny_benchmark / "report.md").read_text()


def test_replication_table_sets_each_runs_figures_beside_the_papers(tiny_benchmark):
    script = pathlib.Path(__file__).resolve().parent.parent / "benchmarks" / "replication_table.py"
    out = subprocess.run(
        [sys.executable, str(script), "--paper-table", "1", "--replicated", str(tiny_benchmark)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    rewards = [
        np.max(np.genfromtxt(tiny_benchmark / f"hmfp_seed{s}" / "episodes.csv", delimiter=",", names=True)["reward"])
        for s in [0, 1]
    ]
    assert f"| max episode reward | +248.0 | {rewards[0]:+.1f} / {rewards[1]:+.1f} |" in out
    assert "| critic loss (last logged) | 0.00061 |" in out and "(seed0 / seed1)" in out


def test_best_model_survives_a_kill_in_the_middle_of_its_swap(tmp_path):
    import shutil

    folder = tmp_path / "kill"
    command = [
        *TINY[:3],
        "hmfp",
        "--seeds",
        "0",
        "--n-timesteps",
        "1024",
        "--eval-freq",
        "1024",
        "--eval-episodes",
        "1",
        "--final-eval-episodes",
        "1",
        "--refresh",
        "1",
        "--output",
        str(folder),
    ]
    benchmark_main(command)
    run = folder / "hmfp_seed0"
    first = json.loads((run / "result.json").read_text())
    # A kill in the middle of best/'s swap: the previous best moved aside to best.old, the new one not yet in place.
    (run / "best").rename(run / "best.old")
    shutil.rmtree(run / "best.tmp", ignore_errors=True)
    (run / "result.json").unlink()
    benchmark_main(command)
    again = json.loads((run / "result.json").read_text())
    assert again["timesteps"] == first["timesteps"] == 1024  # resumed from the checkpoint, not trained again
    assert again["best_eval_timesteps"] == 1024 and again["best_mean_return"] == first["best_mean_return"]
    assert HMFP.load(run / "best" / "best_model.zip").num_timesteps == 1024
    assert not (run / "best.old").exists()


def test_best_model_is_evaluated_with_its_own_normalisation(tmp_path):
    import gymnasium as gym
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    # The walker entry normalises observations; 8 envs x 256 steps is one rollout, before learning_starts.
    folder = tmp_path / "walker"
    benchmark_main(
        [
            "--env",
            "BipedalWalker-v3",
            "--algos",
            "hmfp",
            "--seeds",
            "0",
            "--n-timesteps",
            "2048",
            "--eval-freq",
            "2048",
            "--eval-episodes",
            "1",
            "--final-eval-episodes",
            "1",
            "--output",
            str(folder),
        ]
    )
    run = folder / "hmfp_seed0"
    result = json.loads((run / "result.json").read_text())
    agent = HMFP.load(run / "best" / "best_model.zip")
    raw = DummyVecEnv([lambda: Monitor(gym.make("BipedalWalker-v3"))])
    normalised = VecNormalize.load(str(run / "best" / "vecnormalize.pkl"), raw)
    normalised.training, normalised.norm_reward = False, False
    normalised.seed(evaluation_seed(0, 20_000))
    returns, _ = evaluate_policy(agent, normalised, n_eval_episodes=1, deterministic=True, return_episode_rewards=True)
    assert result["best_returns"] == pytest.approx(returns)


def test_evaluations_step_several_envs_together_and_measure_every_episode(tmp_path, monkeypatch):
    import stable_baselines3.common.callbacks as sb3_callbacks
    import stable_baselines3.common.evaluation as evaluation

    from sb3_hmfp.benchmark.suite import make_specs
    from sb3_hmfp.run import train_run

    calls = []
    real = evaluation.evaluate_policy

    def recording(model, env, n_eval_episodes, **kwargs):
        calls.append((env.num_envs, n_eval_episodes))
        return real(model, env, n_eval_episodes=n_eval_episodes, **kwargs)

    monkeypatch.setattr(evaluation, "evaluate_policy", recording)
    monkeypatch.setattr(sb3_callbacks, "evaluate_policy", recording)  # EvalCallback's, for the periodic ones
    folder = tmp_path / "pendulum"
    # Periodic evaluations of 2 episodes at 512 and 1024 steps, then the last and the best model over 5 each;
    # run in this process (the benchmark command runs each in a process of its own), so that the calls are seen.
    (spec,) = make_specs("Pendulum-v1", ["hmfp"], [0], 1024, 512, 2, 5, None, eval_envs=3)
    result = train_run(spec, folder / spec.name)
    # Never more envs than an evaluation has episodes (a second run: 2 final episodes over 2 envs).
    (small,) = make_specs("Pendulum-v1", ["hmfp"], [1], 1024, 1024, 1, 2, None, eval_envs=3)
    train_run(small, folder / small.name)
    assert calls == [(3, 2), (3, 2), (3, 5), (3, 5), (2, 1), (2, 2), (2, 2)]
    assert len(result["final_returns"]) == 5 and len(result["best_returns"]) == 5
    assert result["spec"]["eval_envs"] == 3
    # How a run is evaluated is no part of the protocol: one folder takes commands with other counts.
    command = [*TINY[:3], "hmfp", "--seeds", "0", "2", "--n-timesteps", "1024", "--eval-freq", "512", "--eval-episodes", "2"]
    benchmark_main([*command, "--final-eval-episodes", "5", "--eval-envs", "1", "--output", str(folder)])
    assert json.loads((folder / "hmfp_seed2" / "result.json").read_text())["spec"]["eval_envs"] == 1


def test_a_step_of_the_system_clock_leaves_training_and_wall_clock_seconds_alone(tmp_path, monkeypatch):
    # The system clock may be set forward while a run trains (NTP, a resumed virtual machine): every duration is
    # measured on the monotonic clock, so that training seconds stay within the run's wall-clock.
    from sb3_hmfp.benchmark.suite import make_specs
    from sb3_hmfp.run import train_run

    real, steps = time.time, iter(range(10**9))
    monkeypatch.setattr(time, "time", lambda: real() + 60.0 * next(steps))  # a minute forward at every reading
    (spec,) = make_specs("Pendulum-v1", ["hmfp"], [0], 1024, 512, 1, 1, None)
    result = train_run(spec, tmp_path / "pendulum" / spec.name)
    curve = read_csv(tmp_path / "pendulum" / spec.name / "curve.csv")
    assert 0 < result["train_seconds"] < result["wall_seconds"] < 600
    assert all(0 < point["train_seconds"] < point["wall_seconds"] < 600 for point in curve)


def test_a_peer_without_an_entry_for_the_env_trains_with_its_earlier_versions_entry_and_the_report_says_so(tmp_path):
    from sb3_hmfp.benchmark.report import write_report
    from sb3_hmfp.benchmark.suite import make_specs
    from sb3_hmfp.checks import read_yml
    from sb3_hmfp.run import run_hyperparams
    from sb3_hmfp.zoo.cli import config_path

    # rl-zoo names its MuJoCo entries for the v4 envs; a benchmark on v5 trains PPO with them, unchanged.
    (spec,) = make_specs("HalfCheetah-v5", ["ppo"], [0], 256, 128, 1, 1, None)
    assert run_hyperparams(spec) == json.loads(json.dumps(read_yml(config_path("ppo", None))["HalfCheetah-v4"]))
    pytest.importorskip("mujoco")
    folder = tmp_path / "cheetah"
    options = "--env HalfCheetah-v5 --algos ppo --seeds 0 --n-timesteps 256 --eval-freq 128 --eval-episodes 1"
    benchmark_main([*options.split(), "--final-eval-episodes", "1", "--output", str(folder)])
    result = json.loads((folder / "ppo_seed0" / "result.json").read_text())
    assert result["config_entry"] == "HalfCheetah-v4" and result["hyperparams"]["learning_rate"] == 2.0633e-05
    assert "ppo trains with its config's `HalfCheetah-v4` entry, unchanged" in write_report(folder)


def test_runs_evaluate_on_episodes_of_their_own():
    # VecEnv.seed(s) seeds env i with s + i: the 10 evaluation envs of every run and stream get seeds no other
    # run's envs get (with seed + 10_000, runs 0 and 1 would share 9 of 10 envs' episodes).
    seeds = [
        {evaluation_seed(run, stream) + env for env in range(10)} for run in range(100) for stream in (1000, 10_000, 20_000)
    ]
    assert len(set.union(*seeds)) == 10 * len(seeds)


def test_episode_budget_ends_runs_and_counts_as_finished(tmp_path):
    from sb3_hmfp.benchmark.suite import make_specs, progress_lines

    folder = tmp_path / "episodes"
    # HMFP's Pendulum entry: 4 envs whose 200-step episodes end together, 256-step rollouts.
    command = [
        *TINY[:3],
        "hmfp",
        "--seeds",
        "0",
        "--n-timesteps",
        "100000",
        "--max-episodes",
        "3",
        "--eval-freq",
        "512",
        "--eval-episodes",
        "1",
        "--final-eval-episodes",
        "1",
        "--refresh",
        "1",
    ]
    benchmark_main([*command, "--output", str(folder)])
    result = json.loads((folder / "hmfp_seed0" / "result.json").read_text())
    # The step all four envs ended their first episode, between two evaluations (at 512 and 1024).
    assert result["episodes"] == 4 and result["timesteps"] == 800
    stamp = os.path.getmtime(folder / "hmfp_seed0" / "result.json")
    benchmark_main([*command, "--output", str(folder)])
    assert os.path.getmtime(folder / "hmfp_seed0" / "result.json") == stamp
    larger = make_specs("Pendulum-v1", ["hmfp"], [0], 100_000, 512, 1, 1, None, max_episodes=3)
    assert progress_lines(folder, larger)[0].endswith("done")


def test_report_gives_each_algorithms_best_evaluation_and_time_to_threshold(tiny_benchmark):
    summary = json.loads((tiny_benchmark / "summary.json").read_text())
    for algo in ["hmfp", "ppo"]:
        bests, seconds = [], []
        for seed in [0, 1]:
            curve = np.genfromtxt(tiny_benchmark / f"{algo}_seed{seed}" / "curve.csv", delimiter=",", names=True)
            bests.append(np.max(curve["mean_return"]))
            hits = curve["train_seconds"][curve["mean_return"] >= summary["threshold"]]
            if len(hits):
                seconds.append(hits[0])
        row = summary["algos"][algo]
        # IQM of two values trims nothing: the mean of each seed's best evaluation.
        assert row["best_eval_iqm"] == pytest.approx(np.mean(bests))
        assert row["threshold_median_seconds"] == (pytest.approx(np.median(seconds)) if seconds else None)
    report = (tiny_benchmark / "report.md").read_text()
    assert "best eval IQM" in report and "training minutes to -200" in report
    longest = max(
        json.loads((tiny_benchmark / f"hmfp_seed{seed}" / "result.json").read_text())["wall_seconds"] for seed in [0, 1]
    )
    assert summary["algos"]["hmfp"]["wall_minutes_max"] == pytest.approx(longest / 60)
    assert "longest run (wall-clock minutes)" in report and "wall-clock minutes to the threshold" in report
    assert f"`{json.loads((tiny_benchmark / 'meta.json').read_text())['commands'][0]['command']}`" in report


def test_progress_shows_a_run_finished_at_a_smaller_budget_as_waiting(tiny_benchmark):
    from sb3_hmfp.benchmark.suite import make_specs, progress_lines

    same = make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 1024, 1, 2, None)
    larger = make_specs("Pendulum-v1", ["hmfp"], [0], 100_000, 1024, 1, 2, None)
    assert progress_lines(tiny_benchmark, same)[0].endswith("done")
    assert progress_lines(tiny_benchmark, larger)[0].endswith("waiting")


def test_report_subcommand_rebuilds_the_same_table(tiny_benchmark, capsys):
    before = (tiny_benchmark / "report.md").read_text()
    (tiny_benchmark / "report.md").unlink()
    benchmark_main(["report", str(tiny_benchmark)])
    assert table_of((tiny_benchmark / "report.md").read_text()) == table_of(before)
    assert table_of(capsys.readouterr().out) == table_of(before)


def test_report_rebuilds_from_the_committed_files_alone(tiny_benchmark, tmp_path, capsys):
    # Checkpoints (and rl-zoo logs, progress) are git-ignored: a clone has only what .gitignore lets through.
    clone = tmp_path / "clone"
    clone.mkdir()
    (clone / "meta.json").write_text((tiny_benchmark / "meta.json").read_text())
    for run in ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]:
        (clone / run).mkdir()
        for name in ["result.json", "curve.csv", "episodes.csv"]:
            (clone / run / name).write_bytes((tiny_benchmark / run / name).read_bytes())
    benchmark_main(["report", str(clone)])
    assert table_of((clone / "report.md").read_text()) == table_of((tiny_benchmark / "report.md").read_text())
    for name in ["returns.png", "episodes_hmfp.png", "episodes_ppo.png"]:
        assert (clone / name).exists(), name


def test_a_finished_run_being_extended_is_reported_unfinished(tiny_benchmark, tmp_path):
    # Extended to a larger budget, a run keeps its old result.json until it finishes again, while its checkpoints
    # (and the committed curve.csv) go beyond it: the report must not count the old result as the new budget's.
    clone = tmp_path / "clone"
    clone.mkdir()
    (clone / "meta.json").write_text((tiny_benchmark / "meta.json").read_text())
    for run in ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]:
        shutil.copytree(tiny_benchmark / run, clone / run, ignore=shutil.ignore_patterns("checkpoint*", "best*", "zoo"))
    curve = (clone / "hmfp_seed0" / "curve.csv").read_text().splitlines()
    last = curve[-1].split(",")
    last[0] = str(int(last[0]) + 1024)  # one more evaluation, beyond the result's steps
    (clone / "hmfp_seed0" / "curve.csv").write_text("\n".join([*curve, ",".join(last)]) + "\n")
    benchmark_main(["report", str(clone)])
    report = (clone / "report.md").read_text()
    assert "| hmfp_seed0 (unfinished) |" in report and "| hmfp_seed1 |" in report
    assert "| hmfp | 1/2 |" in table_of(report)


def test_run_from_before_wall_clock_was_recorded_shows_none_not_a_partial_figure(tiny_benchmark, tmp_path):
    # A folder made before wall-clock was recorded: no wall_seconds in results, curves or checkpoints.
    old = tmp_path / "old"
    shutil.copytree(tiny_benchmark, old)
    for run in ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]:
        result = json.loads((old / run / "result.json").read_text())
        del result["wall_seconds"], result["threshold_wall_seconds"]
        (old / run / "result.json").write_text(json.dumps(result))
        for state_path in (old / run / "checkpoints").glob("*_steps.json"):
            state = json.loads(state_path.read_text())
            del state["wall_seconds"]
            for point in state["curve"]:
                del point["wall_seconds"]
            state_path.write_text(json.dumps(state))
    benchmark_main(["report", str(old)])
    hmfp_row = next(line for line in (old / "report.md").read_text().splitlines() if line.startswith("| hmfp |"))
    assert hmfp_row.split(" | ")[11] == "—"  # longest run (wall-clock minutes)
    # Extending one of its runs: the new session alone is not the run's wall-clock.
    options = ["--env", "Pendulum-v1", "--algos", "hmfp", "--seeds", "0", "--n-timesteps", "3072", *TINY[10:]]
    benchmark_main([*options, "--output", str(old)])
    result = json.loads((old / "hmfp_seed0" / "result.json").read_text())
    assert result["timesteps"] == 3072 and result["wall_seconds"] is None
    curve = read_csv(old / "hmfp_seed0" / "curve.csv")
    assert [p["timesteps"] for p in curve] == [1024, 2048, 3072] and all(p["wall_seconds"] is None for p in curve)


def test_rerun_skips_finished_runs(tiny_benchmark):
    runs = ["hmfp_seed0", "hmfp_seed1", "ppo_seed0", "ppo_seed1"]
    stamps = {run: os.path.getmtime(tiny_benchmark / run / "result.json") for run in runs}
    logs = {run: sorted((tiny_benchmark / run / "zoo").rglob("*")) for run in runs}
    benchmark_main([*TINY, "--output", str(tiny_benchmark)])
    for run in runs:
        # Nothing rewritten and no new rl-zoo experiment folder: the run was not trained again.
        assert os.path.getmtime(tiny_benchmark / run / "result.json") == stamps[run]
        assert sorted((tiny_benchmark / run / "zoo").rglob("*")) == logs[run]


@pytest.mark.slow
def test_killed_benchmark_resumes_unfinished_runs(tmp_path):
    folder = tmp_path / "bench"
    options = "--env Pendulum-v1 --algos hmfp --seeds 0 1 --n-timesteps 4096 --eval-freq 1024 --eval-episodes 1"
    command = benchmark_command(*options.split(), "--final-eval-episodes", "1", "--refresh", "1", "--output", str(folder))
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoints = folder / "hmfp_seed1" / "checkpoints"
    deadline = time.monotonic() + 240
    curve_so_far = folder / "hmfp_seed1" / "curve.csv"
    while time.monotonic() < deadline and not (list(checkpoints.glob("*_steps.json")) and curve_so_far.exists()):
        time.sleep(0.5)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    checkpoint_state = newest_manifest(folder / "hmfp_seed1")
    assert (folder / "hmfp_seed0" / "result.json").exists() and not (folder / "hmfp_seed1" / "result.json").exists()
    saved = json.loads(checkpoint_state.read_text())
    # The unfinished run's curves are on disk beside its checkpoint (a kill may leave them one checkpoint behind).
    written = [int(point["timesteps"]) for point in read_csv(curve_so_far)]
    assert written and written == [point["timesteps"] for point in saved["curve"]][: len(written)]
    # So a clone (checkpoints are git-ignored) reports the unfinished run from the committed files alone.
    clone = tmp_path / "clone"
    (clone / "hmfp_seed1").mkdir(parents=True)
    (clone / "meta.json").write_bytes((folder / "meta.json").read_bytes())
    for name in ["curve.csv", "episodes.csv"]:
        (clone / "hmfp_seed1" / name).write_bytes((folder / "hmfp_seed1" / name).read_bytes())
    benchmark_main(["report", str(clone)])
    assert "| hmfp_seed1 (unfinished) |" in (clone / "report.md").read_text()
    finished_stamp = os.path.getmtime(folder / "hmfp_seed0" / "result.json")
    # Mark the killed session's wall-clock so that the resumed run must be seen to add to it.
    killed_state = json.loads(checkpoint_state.read_text())
    checkpoint_state.write_text(json.dumps(dict(killed_state, wall_seconds=killed_state["wall_seconds"] + 10_000)))

    subprocess.run(command, check=True, capture_output=True, timeout=300)
    assert os.path.getmtime(folder / "hmfp_seed0" / "result.json") == finished_stamp
    result = json.loads((folder / "hmfp_seed1" / "result.json").read_text())
    state = json.loads(newest_manifest(folder / "hmfp_seed1").read_text())
    assert result["timesteps"] == 4096
    assert state["curve"][: len(saved["curve"])] == saved["curve"]  # what was recorded before the kill is kept
    assert [p["timesteps"] for p in state["curve"]] == [1024, 2048, 3072, 4096]
    # Wall-clock is summed over both sessions: the killed one's, up to its last checkpoint, is not lost.
    assert result["wall_seconds"] > killed_state["wall_seconds"] + 10_000


@pytest.mark.parametrize(
    "args, message",
    [
        (["--env", "Pendulum-v1", "--algos", "hmpf"], "unknown --algo 'hmpf' (did you mean 'hmfp'"),
        (["--env", "Pendulum-v9", "--algos", "hmfp"], "unknown --env 'Pendulum-v9'"),
        (["--env", "Swimmer-v5", "--algos", "hmfp"], "hmfp.yml has no entry for 'Swimmer-v5'"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--max-episodes", "0"], "--max-episodes must be a positive"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--time-budget", "0"], "--time-budget must be a positive"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--time-budget", "inf"], "--time-budget must be a positive"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--eval-minutes", "-1"], "--eval-minutes must be a positive"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--eval-freq", "0"], "--eval-freq must be a positive number, got 0"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--eval-episodes", "0"], "--eval-episodes must be a positive"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--eval-envs", "0"], "--eval-envs must be a positive number, got 0"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--torch-threads", "0"], "--torch-threads must be a positive number"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "--seeds", "0", "1", "0"], "--seeds names 0 more than once"),
        (["--env", "Pendulum-v1", "--algos", "hmfp", "ppo", "hmfp"], "--algos names hmfp more than once"),
        # Refused before HMFP's runs train, not after them with a traceback and no report.
        (["--env", "Pendulum-v1", "--algos", "hmfp", "dqn"], "--algos dqn needs a Discrete action space, but Pendulum-v1's"),
    ],
)
def test_bad_input(args, message, tmp_path, capsys):
    with pytest.raises(SystemExit, match=message.replace("(", r"\(")):
        benchmark_main([*args, "--n-timesteps", "1000", "--output", str(tmp_path / "x")])


def test_folder_from_a_different_command_is_refused(tiny_benchmark):
    with pytest.raises(SystemExit, match="holds a benchmark made by a different command.*eval_freq"):
        benchmark_main([*TINY, "--eval-freq", "512", "--output", str(tiny_benchmark)])


def test_machine_speed_counts_this_process_cpu_time_not_the_machines_load(monkeypatch):
    """The speed is CPU time of the probe itself: a process that sleeps (as one does while other processes hold
    the cores) is not slower for it, where wall-clock would halve the figure."""
    from sb3_hmfp.benchmark import suite

    clock = iter(range(100))
    monkeypatch.setattr(suite.time, "process_time", lambda: float(next(clock)))  # 1 CPU second per reading
    speed = suite.machine_speed(env_steps=10, updates=5, repeats=1)
    assert speed == {"env_steps_per_second": 10.0, "updates_per_second": 5.0}


def test_machine_speed_keeps_the_fastest_repeat_of_each_workload(monkeypatch):
    """Runs beside the probe slow some of its repeats: the fastest one is the machine's speed."""
    from sb3_hmfp.benchmark import suite

    # The clock at the start and end of each timed piece in turn (env steps, updates) over three repeats: the env
    # steps take 4, 1 and 2 CPU seconds, the updates 2, 8 and 1.
    clock = iter([0.0, 4.0, 0.0, 2.0, 0.0, 1.0, 0.0, 8.0, 0.0, 2.0, 0.0, 1.0])
    monkeypatch.setattr(suite.time, "process_time", lambda: next(clock))
    speed = suite.machine_speed(env_steps=10, updates=5, repeats=3)
    assert speed == {"env_steps_per_second": 10.0, "updates_per_second": 5.0 / 1.0}


def _meta_with_speeds(*speeds):
    machine = {"cpu": "x", "cores": 2, "torch_threads_per_run": 1, "commit": "abc", "uncommitted_changes": False}
    commands = []
    for i, speed in enumerate(speeds):
        entry_machine = dict(machine, versions={"torch": "2"})
        if speed is not None:
            entry_machine["speed"] = {"env_steps_per_second": speed, "updates_per_second": 100.0}
        commands.append({"date": f"day {i}", "machine": entry_machine})
    return {"commands": commands}


def test_report_says_when_a_folders_runs_come_from_machines_of_different_speeds():
    from sb3_hmfp.benchmark.report import SPEED_TOLERANCE, machine_lines

    same = "\n".join(machine_lines(_meta_with_speeds(1000.0, 1450.0)))
    assert SPEED_TOLERANCE == 1.5 and "Speeds measured apart" not in same and "1,450 walker env steps/s" in same
    different = "\n".join(machine_lines(_meta_with_speeds(1000.0, 300.0)))
    assert "Speeds measured apart" in different and "300 to 1,000 env steps/s" in different
    # Commands from before the benchmark measured speed are named, since nothing says their machine was the same.
    older = "\n".join(machine_lines(_meta_with_speeds(None, 1000.0)))
    assert "not measured for the commands of day 0" in older and "Speeds measured apart" not in older
    assert "not measured" not in "\n".join(machine_lines(_meta_with_speeds(None, None)))
    assert "; commit abc." in same
    installed = _meta_with_speeds(1000.0)
    installed["commands"][0]["machine"]["commit"] = ""
    assert "; no git commit recorded (not a git checkout, or git unavailable)." in "\n".join(machine_lines(installed))


def test_runs_train_with_the_torch_threads_asked_for_and_the_report_names_them(tmp_path):
    # A run may take more than one torch thread (--torch-threads 2); the benchmark's default stays 1.
    folder = tmp_path / "pendulum"
    options = ["--env", "Pendulum-v1", "--algos", "hmfp", "--n-timesteps", "1024", "--eval-freq", "1024"]
    options += ["--eval-episodes", "1", "--final-eval-episodes", "1", "--output", str(folder)]
    benchmark_main([*options, "--seeds", "0", "--torch-threads", "2"])
    assert json.loads((folder / "hmfp_seed0" / "result.json").read_text())["torch_threads"] == 2
    meta = json.loads((folder / "meta.json").read_text())
    assert meta["commands"][0]["machine"]["torch_threads_per_run"] == 2
    report = (folder / "report.md").read_text()
    assert "2 torch threads per run" in report and "differ between" not in report
    benchmark_main([*options, "--seeds", "1"])
    assert json.loads((folder / "hmfp_seed1" / "result.json").read_text())["torch_threads"] == 1
    report = (folder / "report.md").read_text()
    first, second = (entry["date"] for entry in json.loads((folder / "meta.json").read_text())["commands"])
    assert "1 torch thread per run" in report
    assert f"(1 for the commands of {second}; 2 for the commands of {first})" in report


def test_report_on_a_folder_that_is_no_benchmark(tmp_path):
    with pytest.raises(SystemExit, match="is not a benchmark folder"):
        benchmark_main(["report", str(tmp_path)])


def test_episode_metrics_record_walker_hull_velocity():
    model = HMFP("MlpPolicy", "BipedalWalker-v3", n_steps=1600, batch_size=400, n_epochs=1, n_off_policy_updates=0, seed=0)
    metrics = EpisodeMetricsCallback(velocity=WALKER_VELOCITY)
    model.learn(3200, callback=metrics)
    assert metrics.episodes, "episodes end within 1600 steps (time limit)"
    for episode in metrics.episodes:
        assert np.isfinite(episode["mean_velocity"]) and episode["max_velocity"] >= episode["mean_velocity"]
        assert abs(episode["mean_velocity"]) < 20  # m/s: the observation was unscaled by 0.12, not left as is
    assert metrics.episodes[-1]["avg100_reward"] == pytest.approx(np.mean([e["reward"] for e in metrics.episodes]))


@pytest.mark.slow
def test_two_workers_share_a_benchmark_through_an_optuna_grid_study(tmp_path):
    storage = str(tmp_path / "bench.log")
    options = "--env Pendulum-v1 --algos hmfp ppo --seeds 0 --n-timesteps 1024 --eval-freq 1024 --eval-episodes 1"
    command = benchmark_command(*options.split(), "--final-eval-episodes", "1", "--storage", storage, "--study-name", "grid")
    # Machine i trains its runs with i + 1 torch threads.
    workers = [
        subprocess.Popen(
            [*command, "--output", str(tmp_path / f"machine{i}"), "--torch-threads", str(i + 1)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for i in range(2)
    ]
    for worker in workers:
        out, err = worker.communicate(timeout=300)
        assert worker.returncode == 0, err.decode()[-2000:]
    ran = {path.parent.name for i in range(2) for path in (tmp_path / f"machine{i}").glob("*/result.json")}
    assert ran == {"hmfp_seed0", "ppo_seed0"}  # every run done, by one worker or the other
    assert sum(len(list((tmp_path / f"machine{i}").glob("*/result.json"))) for i in range(2)) == 2  # none twice
    for i in range(2):
        for path in (tmp_path / f"machine{i}").glob("*/result.json"):
            assert json.loads(path.read_text())["torch_threads"] == i + 1

    benchmark_main(["report", str(tmp_path / "gathered"), "--storage", storage, "--study-name", "grid"])
    report = (tmp_path / "gathered" / "report.md").read_text()
    assert "| hmfp | 1/1 |" in report and "| ppo | 1/1 |" in report


@pytest.mark.slow
def test_workers_on_postgresql_share_runs_through_the_artifact_store(tmp_path):
    from postgres import postgres_server

    options = "--env Pendulum-v1 --algos hmfp ppo --seeds 0 --n-timesteps 1024 --eval-freq 1024 --eval-episodes 1"
    artifacts = str(tmp_path / "shared-artifacts")
    with postgres_server() as url:
        command = benchmark_command(*options.split(), "--final-eval-episodes", "1", "--storage", url, "--study-name", "pg")
        with pytest.raises(SystemExit, match="needs --artifacts"):
            benchmark_main([*command[3:], "--output", str(tmp_path / "refused")])
        workers = [
            subprocess.Popen(
                [*command, "--artifacts", artifacts, "--output", str(tmp_path / f"machine{i}")],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
            )
            for i in range(2)
        ]
        for worker in workers:
            _, err = worker.communicate(timeout=300)
            assert worker.returncode == 0, err.decode()[-2000:]
        # What a report needs lies in the artifact store; the database holds each run's name and final return only.
        study = optuna.load_study(study_name="pg", storage=url)
        assert all(not trial.user_attrs for trial in study.trials)
        benchmark_main(
            ["report", str(tmp_path / "gathered"), "--storage", url, "--study-name", "pg", "--artifacts", artifacts]
        )
    report = (tmp_path / "gathered" / "report.md").read_text()
    assert "| hmfp | 1/1 |" in report and "| ppo | 1/1 |" in report
    for name in ["hmfp_seed0", "ppo_seed0"]:
        assert sorted(p.name for p in (tmp_path / "gathered" / name).iterdir()) == ["curve.csv", "episodes.csv", "result.json"]


def test_storage_without_study_name_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="--storage needs --study-name"):
        benchmark_main([*TINY, "--storage", str(tmp_path / "x.log"), "--output", str(tmp_path / "b")])


def test_worker_with_another_protocol_than_the_study_is_refused(tmp_path):
    from sb3_hmfp.benchmark.distributed import open_study
    from sb3_hmfp.benchmark.suite import make_specs

    storage = str(tmp_path / "study.log")
    open_study(storage, "bench", make_specs("Pendulum-v1", ["hmfp", "ppo"], [0, 1], 2048, 1024, 1, 2, None))
    with pytest.raises(SystemExit, match=r"different command \(max_episodes: None there, 5 here"):
        benchmark_main(
            [*TINY, "--max-episodes", "5", "--storage", storage, "--study-name", "bench", "--output", str(tmp_path / "b")]
        )
    assert not (tmp_path / "b" / "hmfp_seed0").exists()


def test_a_database_study_retries_stale_trials_through_optunas_current_api(tmp_path):
    # Optuna 4.9 deprecated RetryFailedTrialCallback (it goes in 6.0): the storage must not need it where the new
    # name exists, or a sweep or distributed benchmark breaks on Optuna 6.
    import warnings

    from sb3_hmfp.benchmark.distributed import open_study
    from sb3_hmfp.benchmark.suite import make_specs

    with warnings.catch_warnings():
        warnings.simplefilter("error", FutureWarning)
        specs = make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 1024, 1, 2, None)
        study = open_study(f"sqlite:///{tmp_path / 'study.db'}", "bench", specs)
    storage = study._storage
    storage = getattr(storage, "_backend", storage)  # Optuna wraps an RDB storage in a cache
    retry = getattr(storage, "heartbeat_stale_trial_callback", None) or storage.failed_trial_callback
    assert retry is not None and retry._max_retry == 3
    assert [trial.state for trial in study.trials] == [optuna.trial.TrialState.WAITING]  # the run, enqueued


def test_workers_may_evaluate_with_other_numbers_of_envs_than_the_study(tmp_path):
    from sb3_hmfp.benchmark.distributed import check_same_benchmark, open_study
    from sb3_hmfp.benchmark.suite import make_specs

    storage = str(tmp_path / "study.log")
    study = open_study(storage, "bench", make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 1024, 1, 2, None))
    check_same_benchmark(study, make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 1024, 1, 2, None, eval_envs=1), "bench")
    # A study made before runs had the field: its specs lack it.
    study.set_user_attr("specs", [{k: v for k, v in data.items() if k != "eval_envs"} for data in study.user_attrs["specs"]])
    check_same_benchmark(study, make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 1024, 1, 2, None), "bench")
    with pytest.raises(Exception, match="eval_freq: 1024 there, 512 here"):
        check_same_benchmark(study, make_specs("Pendulum-v1", ["hmfp"], [0], 2048, 512, 1, 2, None), "bench")


@pytest.mark.slow
@pytest.mark.parametrize("when", ["training", "starting"])
def test_runs_stop_when_the_benchmark_process_is_killed(tmp_path, when):
    folder = tmp_path / "bench"
    options = "--env Pendulum-v1 --algos hmfp --seeds 0 --n-timesteps 100000 --eval-freq 1024 --eval-episodes 1"
    command = benchmark_command(*options.split(), "--refresh", "1", "--output", str(folder))
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # Killed once the run trains, or while the run's process is still setting up (its folder just made).
    sign = folder / "hmfp_seed0" / ("progress.json" if when == "training" else "")
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not sign.exists():
        time.sleep(0.05)
    process.kill()  # the benchmark process only, not its run's process
    process.wait()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and _group_alive(process.pid):
        time.sleep(0.5)
    orphaned = _group_alive(process.pid)
    if orphaned:
        os.killpg(process.pid, signal.SIGKILL)
    assert not orphaned, "the run went on training after its benchmark process was killed"
    assert not (folder / "hmfp_seed0" / "result.json").exists()


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


TIMED = [
    "--env",
    "Pendulum-v1",
    "--seeds",
    "0",
    "--n-timesteps",
    "1000000",
    "--time-budget",
    "0.1",
    "--eval-minutes",
    "0.04",
    "--eval-freq",
    "100000",
    "--eval-episodes",
    "1",
    "--final-eval-episodes",
    "1",
    "--refresh",
    "1",
]


def short_update_config(folder: pathlib.Path) -> pathlib.Path:
    """An HMFP Pendulum entry whose rollout and update take a fraction of a second, so that a budget of seconds
    is cut between updates on a loaded machine too."""
    import yaml

    path = folder / "short_updates.yml"
    entry = dict(
        policy="MlpPolicy",
        n_timesteps=100_000,
        n_envs=1,
        n_steps=64,
        batch_size=32,
        n_epochs=2,
        learning_starts=64,
        off_policy_batch_size=32,
        n_off_policy_updates=8,
        policy_kwargs="dict(net_arch=[32])",
    )
    path.write_text(yaml.safe_dump({"Pendulum-v1": entry}))
    return path


@pytest.fixture(scope="module")
def timed_benchmark(tmp_path_factory):
    """On-policy (PPO), off-policy (TD3) and HMFP runs with a 6-second time budget, in one folder."""
    folder = tmp_path_factory.mktemp("timed") / "pendulum"
    config = short_update_config(folder.parent)
    benchmark_main(
        [*TIMED, "--algos", "hmfp", "ppo", "td3", "--n-jobs", "2", "--hmfp-config", str(config), "--output", str(folder)]
    )
    return folder


def test_time_budget_ends_runs_before_their_step_budget_and_says_so(timed_benchmark):
    for algo in ["hmfp", "ppo", "td3"]:
        result = json.loads((timed_benchmark / f"{algo}_seed0" / "result.json").read_text())
        assert result["stopped_by"] == "time_budget", algo
        assert 0 < result["timesteps"] < 1_000_000
        # Stopped at the first env step past the budget: the budget is checked at every step, so the overshoot is
        # the update in progress when it ran out: a fraction of a second for HMFP's short updates and TD3's one-step
        # ones, while PPO's 640 minibatch steps take seconds on a slow, loaded machine. No evaluation comes after the
        # budget but the last.
        assert 6.0 <= result["train_seconds"] < 6.0 + (30.0 if algo == "ppo" else 5.0), algo
        curve = read_csv(timed_benchmark / f"{algo}_seed0" / "curve.csv")
        assert all(point["train_seconds"] < 6.0 for point in curve[:-1]), algo
        # Evaluated on the training clock (every 0.04 minutes, 2.4 s, between updates) although the step interval
        # (100k) is never reached, and once more where the budget ran out. HMFP's short updates and TD3's one-step
        # ones leave steps between the marks; PPO's first update (rl-zoo's 640 minibatch steps) can span the 2.4 s
        # mark and the budget at once on a slow machine, leaving only the last evaluation.
        assert len(curve) >= (1 if algo == "ppo" else 2), algo
        assert curve[-1]["timesteps"] == result["timesteps"]
        assert curve[-1]["train_seconds"] >= 6.0
        assert all(a["train_seconds"] < b["train_seconds"] for a, b in zip(curve, curve[1:]))


def test_report_of_a_mixed_on_and_off_policy_benchmark_has_the_equal_compute_table(timed_benchmark):
    report = (timed_benchmark / "report.md").read_text()
    assert "## At equal compute: 0.1 minutes of training per run" in report
    section = report.split("## At equal compute")[1].split("Per run")[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith(("| algorithm", "| ---"))]
    assert [row.split(" | ")[0] for row in rows] == ["| hmfp", "| ppo", "| td3"]
    header = next(line for line in section.splitlines() if line.startswith("| algorithm"))
    for minutes in ["0.025", "0.05", "0.075", "0.1"]:
        assert f"return at {minutes} min" in header
    assert all("time_budget" in row for row in rows)
    assert rows[0].endswith("| 1.00 |")  # HMFP's speed as a ratio to itself
    summary = json.loads((timed_benchmark / "summary.json").read_text())
    assert summary["time_marks"] == [0.025, 0.05, 0.075, 0.1]
    for algo in ["hmfp", "ppo", "td3"]:
        assert set(summary["algos"][algo]["at_minutes"]) == {"0.025", "0.05", "0.075", "0.1"}
        ratio = summary["algos"][algo]["speed_vs_hmfp"]
        assert ratio == pytest.approx(
            summary["algos"][algo]["steps_per_second"] / summary["algos"]["hmfp"]["steps_per_second"]
        )
    assert (timed_benchmark / "returns_by_minute.png").exists()


def test_return_at_minutes_and_the_minute_grid():
    from sb3_hmfp.benchmark.report import grid_scores, return_at_minutes

    curve = [
        {"timesteps": 100, "train_seconds": 61.0, "mean_return": -50.0},
        {"timesteps": 200, "train_seconds": 121.0, "mean_return": 10.0},
        {"timesteps": 300, "train_seconds": 180.5, "mean_return": 20.0},
    ]
    finished = {"curve": curve, "result": {"timesteps": 300}}
    unfinished = {"curve": curve, "result": None}
    assert return_at_minutes(finished, 1) == -50.0  # the first evaluation once a minute had passed
    assert return_at_minutes(finished, 2) == 10.0
    assert return_at_minutes(finished, 3) == 20.0
    assert return_at_minutes(finished, 10) == 20.0  # ended on its step budget before 10 minutes: its last
    assert return_at_minutes(unfinished, 10) is None  # not there yet
    minutes, scores = grid_scores([finished, unfinished], np.array([0.5, 1.5, 2.5, 3.5]))
    # Before the first evaluation nothing is known; past the unfinished run's last evaluation neither.
    assert minutes.tolist() == [1.5, 2.5]
    assert scores.tolist() == [[-50.0, 10.0], [-50.0, 10.0]]


@pytest.mark.slow
def test_time_budgeted_run_resumes_after_a_kill_without_exceeding_its_budget(tmp_path):
    folder = tmp_path / "bench"
    config = short_update_config(tmp_path)
    options = [*TIMED, "--algos", "hmfp", "--time-budget", "0.2", "--hmfp-config", str(config), "--output", str(folder)]
    command = benchmark_command(*options)
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    run = folder / "hmfp_seed0"
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (
        newest_manifest(run) is not None and len(json.loads(newest_manifest(run).read_text())["curve"]) >= 2
    ):
        time.sleep(0.2)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not (folder / "hmfp_seed0" / "result.json").exists()
    saved = json.loads(newest_manifest(run).read_text())
    assert 0 < saved["train_seconds"] < 12.0

    subprocess.run(command, check=True, capture_output=True, timeout=300)
    result = json.loads((folder / "hmfp_seed0" / "result.json").read_text())
    state = json.loads(newest_manifest(run).read_text())
    assert result["stopped_by"] == "time_budget" and result["timesteps"] < 1_000_000
    assert state["curve"][: len(saved["curve"])] == saved["curve"]  # the killed piece's evaluations are kept
    # The budget is summed over both pieces: the resumed piece trained only what was left of the 12 seconds.
    assert 12.0 <= result["train_seconds"] < 12.0 + 5.0
    resumed = [p for p in state["curve"] if p["timesteps"] > saved["timesteps"]]
    assert resumed and all(p["train_seconds"] > saved["train_seconds"] for p in resumed)
    # Started again once finished, it is not trained further.
    stamp = os.path.getmtime(folder / "hmfp_seed0" / "result.json")
    benchmark_main(options)
    assert os.path.getmtime(folder / "hmfp_seed0" / "result.json") == stamp


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--output", "FILE"], "--output FILE is a file, not a folder"),
        (["--storage", "postgresql://u@127.0.0.1:abc/db", "--study-name", "s"], "its port must be a number"),
        (
            ["--storage", "postgresql://u:s3cret@127.0.0.1:1/db", "--study-name", "s"],
            "--storage postgresql://u:***@127.0.0.1:1/db: cannot reach the database",
        ),
    ],
    ids=["output-is-a-file", "port", "unreachable-database"],
)
def test_bad_output_or_storage_gets_one_line(extra, message, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("")
    extra = [str(afile) if arg == "FILE" else arg for arg in extra]
    command = benchmark_command("--env", "Pendulum-v1", "--algos", "hmfp", "--n-timesteps", "100", *extra)
    if "--output" not in extra:
        command += ["--output", str(tmp_path / "out")]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    lines = result.stderr.strip().splitlines()
    assert result.returncode != 0 and len(lines) == 1, result.stderr[-2000:]
    assert message.replace("FILE", str(afile)) in lines[0] and "s3cret" not in result.stderr + result.stdout


BENCHMARK_CONFIGS = sorted((pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "configs").glob("*.yml"))


@pytest.mark.parametrize("path", BENCHMARK_CONFIGS, ids=[path.stem for path in BENCHMARK_CONFIGS])
def test_every_benchmark_config_is_a_valid_hmfp_entry(path):
    # A misspelt option or an impossible value fails here, not an hour into a screen: the model is built whole
    # (policy, critic and buffer, whose set-up checks the policy's options), on a small buffer.
    from sb3_hmfp.checks import read_yml
    from sb3_hmfp.config import normalize_kwargs, to_hmfp_kwargs

    entries = read_yml(path)
    assert entries, f"{path} has no entry"
    for env_id, entry in entries.items():
        if needs_missing_mujoco(env_id):
            pytest.skip(f"{env_id} needs the mujoco extra, which Python 3.10's test extras leave out")
        kwargs = to_hmfp_kwargs(dict(entry))
        normalize_kwargs(entry)
        needed = max(kwargs.get("learning_starts", 0), kwargs.get("off_policy_batch_size", 0), 1000)
        kwargs["buffer_size"] = min(kwargs.get("buffer_size", needed), needed)  # what the updates wait for
        model = HMFP(entry.get("policy", "MlpPolicy"), env_id, **kwargs)
        assert model.n_off_policy_updates == entry.get("n_off_policy_updates", model.n_off_policy_updates)
        assert model.policy.n_quantiles == kwargs.get("policy_kwargs", {}).get("n_quantiles")


def test_two_commands_started_together_into_one_folder_both_enter_its_meta(tmp_path, monkeypatch):
    # The screen scripts start one command per seed side by side into one folder; each measures the machine
    # (seconds) before adding itself to meta.json, and neither may write over the other's command and runs.
    import threading

    from sb3_hmfp.benchmark import suite

    def slow_machine_info(torch_threads=1):
        time.sleep(0.5)
        return {"cpu": "test", "torch_threads_per_run": torch_threads}

    monkeypatch.setattr(suite, "machine_info", slow_machine_info)
    folder = tmp_path / "bench"
    specs = {seed: suite.make_specs("Pendulum-v1", ["hmfp"], [seed], 1000, 500, 2, 2, None) for seed in (1, 2)}
    threads = [
        threading.Thread(target=suite.check_folder, args=(folder, specs[seed], f"command for seed {seed}")) for seed in (1, 2)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    meta = json.loads((folder / "meta.json").read_text())
    assert sorted(entry["command"] for entry in meta["commands"]) == ["command for seed 1", "command for seed 2"]
    assert meta["runs"] == ["hmfp_seed1", "hmfp_seed2"]


def _git(root, *args):
    subprocess.run(["git", *args], cwd=root, check=True, capture_output=True)


def test_git_state_leaves_result_folders_out_of_uncommitted_changes(tmp_path):
    # A benchmark writes into its committed result folder as it runs: that is not a change of the code it ran.
    from sb3_hmfp.benchmark import suite

    _git(tmp_path, "init", "-q")
    (tmp_path / "sb3_hmfp").mkdir()
    (tmp_path / "sb3_hmfp" / "algo.py").write_text("x = 1\n")
    (tmp_path / "benchmarks" / "results" / "walker").mkdir(parents=True)
    (tmp_path / "benchmarks" / "results" / "walker" / "curve.csv").write_text("timesteps\n")
    _git(tmp_path, "add", "-A")
    assert suite.git_state(tmp_path) == ("", False)  # no commit yet
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false", "commit", "-qm", "init")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    assert suite.git_state(tmp_path) == (head, False)
    (tmp_path / "benchmarks" / "results" / "walker" / "curve.csv").write_text("timesteps\n1000\n")
    (tmp_path / "untracked.txt").write_text("scratch\n")
    assert suite.git_state(tmp_path) == (head, False)
    (tmp_path / "sb3_hmfp" / "algo.py").write_text("x = 2\n")
    assert suite.git_state(tmp_path) == (head, True)
    # An installed copy below the checkout's top (a wheel in a venv inside a clone) is not that commit's code.
    assert suite.git_state(tmp_path / "sb3_hmfp") == ("", False)
    outside = tmp_path.parent / f"{tmp_path.name}-outside"  # a folder in no git checkout
    outside.mkdir()
    assert suite.git_state(outside) == ("", False)
    assert suite.git_state(tmp_path.parent / "no-such-folder") == ("", False)


def test_ctrl_c_ends_the_benchmark_in_one_line_that_says_how_to_resume(tmp_path, monkeypatch):
    from sb3_hmfp.benchmark import __main__ as command

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(command, "run_suite", interrupted)
    with pytest.raises(SystemExit) as stopped:
        benchmark_main([*TINY, "--output", str(tmp_path / "x")])
    assert str(stopped.value) == "interrupted: run the same command again to resume each run from its newest checkpoint"


def test_the_reports_iqm_is_rliables_to_the_last_bit():
    from rliable import metrics

    from sb3_hmfp.benchmark.report import iqm

    generator = np.random.default_rng(0)
    for size in [1, 2, 3, 4, 5, 7, 8, 10, 17, 100]:
        for scores in (generator.normal(size=size) * 100, np.round(generator.normal(size=size)), np.arange(size)):
            assert iqm(scores) == metrics.aggregate_iqm(scores)
            assert iqm(scores.reshape(-1, 1)) == metrics.aggregate_iqm(scores.reshape(-1, 1))
