"""Every script in examples/ runs, on a tiny budget, and produces what it is meant to produce."""

import ast
import csv
import json
import os
import pathlib
import re
import subprocess
import sys

import optuna
import pytest
from PIL import Image

from sb3_hmfp import HMFP

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parent.parent / "examples"
EXAMPLES = sorted(EXAMPLES_DIR.glob("*.py"))

#: The knobs every example reads its budget from, set tiny here (the examples' defaults are for users).
TINY = {
    "HMFP_EXAMPLE_TIMESTEPS": "1024",
    "HMFP_EXAMPLE_EPISODES": "1",
    "HMFP_EXAMPLE_TRIALS": "1",
    "HMFP_EXAMPLE_FRAMES": "3",
    "HMFP_EXAMPLE_SEEDS": "0",
}
#: Command-line arguments of the examples that take some.
ARGS = {"optuna_sweep.py": ["--cli"]}


def number(pattern: str, text: str) -> float:
    match = re.search(pattern, text)
    assert match, f"no match for {pattern!r} in:\n{text[-3000:]}"
    return float(match.group(1))


def check_quickstart(out: pathlib.Path, stdout: str) -> None:
    number(r"Evaluation after (\d+) steps: mean reward -?[\d.]+ \+/- [\d.]+", stdout)
    assert "action for the first observation" in stdout
    assert HMFP.load(out / "quickstart" / "hmfp_pendulum.zip").num_timesteps >= int(TINY["HMFP_EXAMPLE_TIMESTEPS"])


def check_callbacks(out: pathlib.Path, stdout: str) -> None:
    folder = out / "callbacks"
    for name in ["model.zip", "vecnormalize.pkl", "eval/best_model.zip", "eval/evaluations.npz"]:
        assert (folder / name).is_file(), name
    assert list((folder / "tb").glob("hmfp_pendulum_1/events.out.tfevents.*")), "TensorBoard events"
    assert list((folder / "checkpoints").glob("hmfp_*_steps.zip"))
    assert list((folder / "checkpoints").glob("hmfp_vecnormalize_*_steps.pkl"))
    number(r"Reloaded model with its VecNormalize statistics: mean reward (-?[\d.]+)", stdout)


def check_resume(out: pathlib.Path, stdout: str) -> None:
    folder = out / "resume"
    for name in ["hmfp_pendulum.zip", "replay_buffer.pkl", "hmfp_pendulum_resumed.zip"]:
        assert (folder / name).is_file(), name
    saved = number(r"Saved after (\d+) steps", stdout)
    assert number(r"Loaded at (\d+) steps, replay buffer of (?:\d+)", stdout) == saved
    stored = number(r"Loaded at \d+ steps, replay buffer of (\d+)", stdout)
    assert stored == number(r"Saved after \d+ steps, replay buffer of (\d+)", stdout) > 0, "the buffer came back"
    assert number(r"Resumed training ended at (\d+) steps", stdout) > saved, "the step count went on"
    assert number(r"Resumed training ended at \d+ steps, replay buffer of (\d+)", stdout) > stored
    assert HMFP.load(folder / "hmfp_pendulum_resumed.zip").num_timesteps > saved


def check_custom_env(out: pathlib.Path, stdout: str) -> None:
    assert "check_env: Reach passes" in stdout
    number(r"Reach-v0 after \d+ steps: mean reward (-?[\d.]+)", stdout)
    assert (out / "custom_env" / "hmfp_reach.zip").is_file()


def check_optuna(out: pathlib.Path, stdout: str) -> None:
    number(r"Python sweep: best mean reward (-?[\d.]+)", stdout)
    trials = int(TINY["HMFP_EXAMPLE_TRIALS"])
    assert len((out / "optuna" / "python_sweep.csv").read_text().strip().splitlines()) == 1 + trials  # header, trials
    journal = out / "optuna" / "zoo" / "optuna" / "hmfp_Pendulum-v1.log"
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    zoo_trials = optuna.load_study(study_name="hmfp_Pendulum-v1", storage=storage).trials
    assert len(zoo_trials) == trials and all(trial.state.is_finished() for trial in zoo_trials)
    assert list((out / "optuna" / "zoo" / "hmfp").glob("report_Pendulum-v1_*.csv")), "rl-zoo's sweep report"
    assert number(r"CLI sweep: (\d+) trials", stdout) == trials
    # Equivalent sweeps: the same search space and sampler seed give the same first trial.
    with open(out / "optuna" / "python_sweep.csv") as file:
        first = next(csv.DictReader(file))
    for name, value in zoo_trials[0].params.items():
        cell = first[f"params_{name}"]
        assert cell == str(value) or float(cell) == pytest.approx(value), name


def check_benchmark(out: pathlib.Path, stdout: str) -> None:
    folder = out / f"benchmark_{TINY['HMFP_EXAMPLE_TIMESTEPS']}"
    assert (folder / "report.md").is_file() and (folder / "returns.png").is_file()
    summary = json.loads((folder / "summary.json").read_text())
    assert set(summary["algos"]) == {"hmfp", "ppo"}
    assert all(row["finished"] == row["runs"] == 1 for row in summary["algos"].values())
    rows = [line for line in stdout.splitlines() if line.startswith("| hmfp |") or line.startswith("| ppo |")]
    assert len(rows) == 2, stdout[-3000:]
    assert "| algorithm |" in stdout


def check_walker_gif(out: pathlib.Path, stdout: str) -> None:
    with Image.open(out / "walker.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames == 3 and gif.size == (300, 200)
    assert "Rendered 3 frames" in stdout


#: What each example must produce: a key for every script in examples/.
CHECKS = {
    "quickstart.py": check_quickstart,
    "callbacks_tensorboard_vecnormalize.py": check_callbacks,
    "resume_with_replay_buffer.py": check_resume,
    "custom_env.py": check_custom_env,
    "optuna_sweep.py": check_optuna,
    "side_by_side_benchmark.py": check_benchmark,
    "walker_gif.py": check_walker_gif,
}


def test_every_example_is_checked_documented_and_listed():
    names = [path.name for path in EXAMPLES]
    assert sorted(CHECKS) == names, "add a check to CHECKS for every script in examples/ (and only for those)"
    readme = (EXAMPLES_DIR / "README.md").read_text()
    for path in EXAMPLES:
        docstring = ast.get_docstring(ast.parse(path.read_text()))
        assert docstring and f"python examples/{path.name}" in docstring, f"{path.name}: docstring with how to run it"
        assert f"`{path.name}`" in readme, f"{path.name} is not listed in examples/README.md"
        assert 'if __name__ == "__main__":' in path.read_text(), f"{path.name}: needs a main guard"


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda path: path.name)
def test_example_runs_and_produces_its_output(example, tmp_path):
    check = CHECKS.get(example.name)
    assert check is not None, f"{example.name} has no entry in CHECKS"
    out = tmp_path / "out"
    env = {key: value for key, value in os.environ.items() if not key.startswith("HMFP_EXAMPLE_")}
    # One torch thread: the examples' small networks are fastest so, and the test shares the cores.
    env.update(TINY, HMFP_EXAMPLE_OUTPUT=str(out), OMP_NUM_THREADS="1", MPLBACKEND="Agg", SDL_VIDEODRIVER="dummy")
    result = subprocess.run(
        [sys.executable, str(example), *ARGS.get(example.name, [])],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, f"{example.name} failed:\n{result.stdout[-3000:]}\n{result.stderr[-5000:]}"
    check(out, result.stdout)
