"""
Figures of a run made by rl-zoo's train rather than by the benchmark (``benchmarks/run_hardcore_transfer.sh``):
its raw logs (``evaluations.npz`` and the ``*.monitor.csv`` files) are copied into a result folder's ``raw/``,
and ``eval_curve.csv`` (the periodic deterministic evaluations) and ``training_episodes.json`` (the paper's
per-run figures from the training episodes, as the benchmark report gives them) are written from them::

    python benchmarks/summarise_zoo_run.py LOG_DIR benchmarks/results/BipedalWalkerHardcore-v3-transfer
"""

import argparse
import csv
import json
import pathlib
import shutil

import numpy as np


def main(argv: list[str] | None = None) -> dict:
    from stable_baselines3.common.monitor import load_results

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log_dir", type=pathlib.Path, help="rl-zoo's run folder (LOG_FOLDER/ALGO/ENV_ID_N)")
    parser.add_argument("output", type=pathlib.Path, help="the result folder")
    args = parser.parse_args(argv)
    evaluations = args.log_dir / "evaluations.npz"
    monitors = sorted(args.log_dir.glob("*.monitor.csv"))
    if not evaluations.is_file() or not monitors:
        parser.error(f"{args.log_dir} has no evaluations.npz or no *.monitor.csv: not an rl-zoo run folder")
    raw = args.output / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    for path in [evaluations, *monitors]:
        shutil.copy(path, raw / path.name)

    data = np.load(raw / "evaluations.npz")
    with open(args.output / "eval_curve.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["timesteps", "mean_return", "std_return"])
        for timesteps, returns in zip(data["timesteps"], data["results"]):
            writer.writerow([int(timesteps), float(np.mean(returns)), float(np.std(returns))])

    episodes = load_results(str(raw))  # every env's episodes, in the order they ended
    enough = len(episodes) >= 100  # no 100-episode average before 100 episodes (as the benchmark report)
    summary = {
        "training_episodes": len(episodes),
        "env_steps_in_episodes": int(episodes["l"].sum()),
        "max_episode_reward": float(episodes["r"].max()),
        "max_100_episode_average": float(episodes["r"].rolling(100).mean().max()) if enough else None,
        "last_100_episode_average": float(episodes["r"].tail(100).mean()) if enough else None,
        "training_wall_minutes": float(episodes["t"].max() / 60),
    }
    (args.output / "training_episodes.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    main()
