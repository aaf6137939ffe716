"""The run protocol's files (``sb3_hmfp.checkpoints``), as the main job and the benchmark use them."""

import json
import os
import pathlib
import shutil

import pytest
import yaml

from sb3_hmfp import checkpoints
from sb3_hmfp.benchmark.__main__ import main as benchmark_main
from sb3_hmfp.run import RunSpec, read_csv, train_run
from sb3_hmfp.walker import train_walker

TINY_RUN = [
    "--env", "Pendulum-v1", "--algos", "hmfp", "--seeds", "0", "--n-timesteps", "1024", "--eval-freq", "512",
    "--eval-episodes", "1", "--final-eval-episodes", "1", "--refresh", "1",
]  # fmt: skip


@pytest.fixture
def fsynced(monkeypatch):
    """The names of the files flushed with ``os.fsync``, in order, and the order of every write of a manifest."""
    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(descriptor: int) -> None:
        events.append("fsync " + os.readlink(f"/proc/self/fd/{descriptor}"))
        real_fsync(descriptor)

    def replace(source, destination, *args, **kwargs) -> None:
        events.append(f"replace {os.path.realpath(destination)}")
        real_replace(source, destination, *args, **kwargs)

    monkeypatch.setattr(checkpoints.os, "fsync", fsync)
    monkeypatch.setattr(checkpoints.os, "replace", replace)
    return events


def test_main_job_flushes_every_checkpoint_file_before_its_manifest(tmp_path, fsynced):
    config = tmp_path / "hmfp.yml"
    entry = dict(
        n_timesteps=256, policy="MlpPolicy", n_envs=2, normalize="dict(norm_obs=True, norm_reward=False)", n_steps=64,
        batch_size=64, n_off_policy_updates=2, learning_starts=0,
        policy_kwargs="dict(net_arch=dict(pi=[16], vf=[16], qf=[16]))",
    )  # fmt: skip
    config.write_text(yaml.safe_dump({"Pendulum-v1": entry}))
    output = tmp_path / "run"
    train_walker(
        output, env_id="Pendulum-v1", hyperparams=config, save_freq=128, eval_freq=10_000, final_eval_episodes=1,
        progress_bar=False,
    )  # fmt: skip
    folder = (output / "checkpoints").resolve()
    for steps in (128, 256):
        manifest = events_index(fsynced, f"replace {folder / f'hmfp_{steps}_steps.json'}")
        for kind in ("", "replay_buffer_", "vecnormalize_"):
            name = f"hmfp_{kind}{steps}_steps." + ("zip" if not kind else "pkl")
            assert events_index(fsynced, f"fsync {folder / name}") < manifest, name
    # The final model and statistics: flushed under a temporary name, then renamed.
    model = (output / "hmfp_Pendulum-v1.zip").resolve()
    assert events_index(fsynced, f"fsync {model.with_name('hmfp_Pendulum-v1.tmp.zip')}") < events_index(
        fsynced, f"replace {model}"
    )
    assert not list(output.glob("*.tmp*"))


def test_benchmark_flushes_every_checkpoint_file_before_its_manifest(tmp_path, fsynced):
    # In this process (the benchmark command runs each run in a process of its own, out of the fixture's reach).
    spec = RunSpec("hmfp", "Pendulum-v1", 0, 1024, eval_freq=512, eval_episodes=1, final_eval_episodes=1)
    train_run(spec, tmp_path / "bench" / "hmfp_seed0")
    folder = (tmp_path / "bench" / "hmfp_seed0" / "checkpoints").resolve()
    for steps in (512, 1024):  # a checkpoint after each evaluation
        manifest = events_index(fsynced, f"replace {folder / f'hmfp_{steps}_steps.json'}")
        for name in (f"hmfp_{steps}_steps.zip", f"hmfp_replay_buffer_{steps}_steps.pkl"):
            assert events_index(fsynced, f"fsync {folder / name}") < manifest, name
    assert json.loads((folder / "hmfp_1024_steps.json").read_text())["files"] == [
        "hmfp_1024_steps.zip",
        "hmfp_replay_buffer_1024_steps.pkl",
    ]


def events_index(events: list[str], event: str) -> int:
    assert event in events, f"{event!r} never happened"
    return events.index(event)


@pytest.fixture(scope="module")
def finished_benchmark(tmp_path_factory) -> pathlib.Path:
    folder = tmp_path_factory.mktemp("finished") / "bench"
    benchmark_main([*TINY_RUN, "--output", str(folder)])
    return folder


@pytest.mark.parametrize("damage", ["truncated model", "truncated replay buffer", "missing model", "missing replay buffer"])
def test_benchmark_resume_skips_a_damaged_checkpoint_with_one_line(finished_benchmark, tmp_path, damage, capsys):
    folder = tmp_path / "bench"
    shutil.copytree(finished_benchmark, folder)
    run = folder / "hmfp_seed0"
    # The newest checkpoint, damaged after its manifest was written (a full or failing disk); the one before is kept.
    name = {"model": "hmfp_1024_steps.zip", "replay buffer": "hmfp_replay_buffer_1024_steps.pkl"}[damage.split(" ", 1)[1]]
    path = run / "checkpoints" / name
    if damage.startswith("missing"):
        path.unlink()
    else:
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    capsys.readouterr()
    steps, state = checkpoints.resume_point(run / "checkpoints", "hmfp")
    assert steps == state["timesteps"] == 512
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("warning:")]
    assert len(lines) == 1 and name in lines[0]
    assert checkpoints.newest_manifest(run / "checkpoints", "hmfp")["timesteps"] == 1024  # the report reads it alone

    if damage != "truncated model":
        return
    (run / "result.json").unlink()
    benchmark_main([*TINY_RUN, "--output", str(folder)])  # resumes from the good one and finishes
    result = json.loads((run / "result.json").read_text())
    # From 512 steps (a checkpoint taken inside a rollout), the rollouts of 1024 steps go on to the budget.
    assert result["timesteps"] >= 1024 and [point["timesteps"] for point in read_csv(run / "curve.csv")][0] == 512
    checkpoints.check_readable(run / "checkpoints" / "hmfp_1024_steps.zip")  # saved again over the damaged one


def test_benchmark_run_whose_checkpoints_all_fail_to_read_is_not_started_over(finished_benchmark, tmp_path):
    folder = tmp_path / "bench"
    shutil.copytree(finished_benchmark, folder)
    run_dir = folder / "hmfp_seed0"
    (run_dir / "result.json").unlink()
    for model in (run_dir / "checkpoints").glob("hmfp_*_steps.zip"):
        model.write_bytes(b"")
    with pytest.raises(ValueError, match="none of its checkpoints reads back"):
        train_run(RunSpec("hmfp", "Pendulum-v1", 0, 1024, eval_freq=512, eval_episodes=1, final_eval_episodes=1), run_dir)
    assert sorted(p.name for p in (run_dir / "checkpoints").glob("*.json")) == ["hmfp_1024_steps.json", "hmfp_512_steps.json"]


def test_a_save_that_fails_midway_leaves_the_previous_file(tmp_path):
    path = tmp_path / "model.zip"
    path.write_bytes(b"the previous model")

    def failing_save(tmp: pathlib.Path) -> None:
        tmp.write_bytes(b"half of a new")
        raise OSError("No space left on device")

    with pytest.raises(OSError, match="No space"):
        checkpoints.save_durably(failing_save, path)
    assert path.read_bytes() == b"the previous model"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]  # no half-written file left beside it
    checkpoints.save_durably(lambda tmp: tmp.write_bytes(b"new"), path)
    assert path.read_bytes() == b"new" and sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]


def test_check_readable_names_the_file_that_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="model.zip is missing"):
        checkpoints.check_readable(tmp_path / "model.zip")
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="model.zip is not a model zip"):
        checkpoints.check_readable(tmp_path / "model.zip")


@pytest.mark.parametrize("recorded", ["finished at a smaller budget", "unfinished"])
def test_benchmark_refuses_to_extend_results_that_came_without_their_checkpoint(finished_benchmark, tmp_path, recorded):
    # A result folder as git holds it (a fresh clone, another machine): results, no git-ignored checkpoint.
    folder = tmp_path / "bench"
    shutil.copytree(finished_benchmark, folder)
    run = folder / "hmfp_seed0"
    shutil.rmtree(run / "checkpoints")
    if recorded == "unfinished":
        (run / "result.json").unlink()
    curve, meta = (run / "curve.csv").read_text(), (folder / "meta.json").read_text()
    budget = TINY_RUN.index("--n-timesteps") + 1
    longer = [*TINY_RUN[:budget], "2048", *TINY_RUN[budget + 1 :]]
    with pytest.raises(SystemExit, match=r"hmfp_seed0 holds results \(.*curve.csv.*\) but no checkpoint to go on from"):
        benchmark_main([*longer, "--output", str(folder)])
    assert (run / "curve.csv").read_text() == curve and (folder / "meta.json").read_text() == meta  # nothing overwritten
    if recorded == "finished at a smaller budget":  # at its own budget it is finished: nothing to run, the report
        benchmark_main([*TINY_RUN, "--output", str(folder)])
        assert (run / "curve.csv").read_text() == curve


@pytest.mark.parametrize("recorded", ["finished", "unfinished"])
def test_benchmark_refuses_a_run_made_with_another_config_entry(finished_benchmark, tmp_path, monkeypatch, recorded):
    # The shipped entry changed after the run: finished, it would stand in the report for a config it did not run;
    # resumed, it would mix the two.
    from sb3_hmfp.config import DEFAULT_HYPERPARAMS
    from sb3_hmfp.zoo import cli

    folder = tmp_path / "bench"
    shutil.copytree(finished_benchmark, folder)
    run_dir = folder / "hmfp_seed0"
    shipped = yaml.safe_load(DEFAULT_HYPERPARAMS.read_text())
    result = json.loads((run_dir / "result.json").read_text())
    assert result["hyperparams"] == json.loads(json.dumps(shipped["Pendulum-v1"], sort_keys=True, default=str))
    args = [*TINY_RUN, "--output", str(folder)]
    if recorded == "unfinished":  # killed before its result: only the checkpoint says what it trained with
        (run_dir / "result.json").unlink()
        budget = args.index("--n-timesteps") + 1
        args[budget] = "2048"
    changed = dict(shipped, **{"Pendulum-v1": dict(shipped["Pendulum-v1"], learning_rate=0.0123)})
    (tmp_path / "hmfp.yml").write_text(yaml.safe_dump(changed))
    monkeypatch.setattr(cli, "DEFAULT_HYPERPARAMS", tmp_path / "hmfp.yml")
    curve = (run_dir / "curve.csv").read_text()
    refusal = r"hmfp_seed0 was trained with another hmfp config for Pendulum-v1 .*\(changed: learning_rate\)"
    with pytest.raises(SystemExit, match=refusal):
        benchmark_main(args)
    assert (run_dir / "curve.csv").read_text() == curve  # nothing overwritten
    monkeypatch.setattr(cli, "DEFAULT_HYPERPARAMS", DEFAULT_HYPERPARAMS)  # the entry it ran with: it goes on
    benchmark_main(args)
    assert json.loads((run_dir / "result.json").read_text())["hyperparams"] == result["hyperparams"]


def test_a_folder_of_another_protocol_is_refused_as_such_before_its_runs_are_looked_at(finished_benchmark, tmp_path):
    # Its runs are not this command's to resume or extend: the refusal names the protocol, not their checkpoints.
    folder = tmp_path / "bench"
    shutil.copytree(finished_benchmark, folder)
    shutil.rmtree(folder / "hmfp_seed0" / "checkpoints")
    other = [*TINY_RUN, "--output", str(folder)]
    other[other.index("--eval-freq") + 1] = "256"
    with pytest.raises(SystemExit, match=r"holds a benchmark made by a different command \(eval_freq: 512 there, 256 here\)"):
        benchmark_main(other)
