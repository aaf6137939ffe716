"""
A side-by-side benchmark of HMFP and SB3's PPO on Pendulum-v1 from Python, and its report table.

    python examples/side_by_side_benchmark.py

Each (algorithm, seed) runs in its own process with its tuned config (HMFP: hyperparams/hmfp.yml,
PPO: rl-zoo's), under one protocol: a separate deterministic evaluation env every ``eval_freq`` steps,
final evaluations of the last and the best model, resumable folders (run it again: finished runs are
skipped). The same with the command line (see docs/guide/benchmark.md)::

    python -m sb3_hmfp.benchmark --env Pendulum-v1 --algos hmfp ppo --seeds 0 1 2 --n-timesteps 20000 \\
        --eval-freq 5000 --eval-episodes 10 --final-eval-episodes 100 --n-jobs 2 --output runs/examples/benchmark_20000
    python -m sb3_hmfp.benchmark report runs/examples/benchmark_20000

Budget: ``HMFP_EXAMPLE_TIMESTEPS`` per run (default 20,000), ``HMFP_EXAMPLE_SEEDS`` (default "0 1 2"),
``HMFP_EXAMPLE_EPISODES`` per periodic evaluation (default 10; the final ones use ten times as many).
Output: ``$HMFP_EXAMPLE_OUTPUT/benchmark_<timesteps>`` (default ``runs/examples/...``) with ``report.md``,
``summary.json`` and figures.
"""

import os
import pathlib
import re

from sb3_hmfp.benchmark.report import write_report
from sb3_hmfp.benchmark.suite import make_specs, run_suite

TIMESTEPS = int(os.environ.get("HMFP_EXAMPLE_TIMESTEPS", 20_000))
SEEDS = [int(seed) for seed in os.environ.get("HMFP_EXAMPLE_SEEDS", "0 1 2").split()]
EPISODES = int(os.environ.get("HMFP_EXAMPLE_EPISODES", 10))
# One folder per budget: a folder holds one protocol (its evaluation frequency depends on the budget here).
OUTPUT = pathlib.Path(os.environ.get("HMFP_EXAMPLE_OUTPUT", "runs/examples")) / f"benchmark_{TIMESTEPS}"


def main() -> None:
    specs = make_specs(
        "Pendulum-v1",
        algos=["hmfp", "ppo"],
        seeds=SEEDS,
        n_timesteps=TIMESTEPS,
        eval_freq=max(TIMESTEPS // 4, 1),
        eval_episodes=EPISODES,
        final_eval_episodes=10 * EPISODES,
        threshold=None,  # None: the env's default (-200 for Pendulum-v1)
    )
    command = f"HMFP_EXAMPLE_TIMESTEPS={TIMESTEPS} python examples/side_by_side_benchmark.py"  # recorded in meta.json
    run_suite(OUTPUT, specs, n_jobs=min(2, os.cpu_count() or 1), command=command)  # one process per run, 2 at a time
    report = write_report(OUTPUT)  # report.md, summary.json and the figures, from the runs' folders
    # The report's tables (per algorithm, then per run), without the protocol text around them.
    print("\n\n".join(table.strip() for table in re.findall(r"(?m)^(?:\|.*\n)+", report)))
    print(f"Full report: {OUTPUT / 'report.md'}")


if __name__ == "__main__":
    main()
