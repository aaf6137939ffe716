"""
The paper's table rows beside the replicated and the tuned runs' figures, from benchmark folders.

    python benchmarks/replication_table.py --paper-table 1 --replicated benchmarks/results/paper-BipedalWalker-v3 \
        --tuned benchmarks/results/archive/BipedalWalker-v3-epochs10

Every figure is per run (seed 0 / seed 1 / ...), from the runs' training episodes as the report's per-run
table gives them (``sb3_hmfp.benchmark.report.run_rows``); nothing is averaged away.
"""

import argparse
import pathlib

from sb3_hmfp.benchmark.report import run_rows

#: The paper's tables 1 (BipedalWalker-v3) and 2 (BipedalWalkerHardcore-v3), as printed.
PAPER = {
    1: {
        "max_episode_reward": "+248.0",
        "max_avg100_reward": "−87.0",
        "critic_loss": "0.00061",
        "mean_velocity_last100": "2.84 m/s (average)",
        "max_velocity": "—",
        "train_minutes": "59 hours",
    },
    2: {
        "max_episode_reward": "+244.0",
        "max_avg100_reward": "+98.3",
        "critic_loss": "0.0124",
        "mean_velocity_last100": "—",
        "max_velocity": "3.64 m/s (maximum)",
        "train_minutes": "52 hours",
    },
}
ROWS = [
    ("max episode reward", "max_episode_reward", "{:+.1f}"),
    ("max 100-episode average reward", "max_avg100_reward", "{:+.1f}"),
    ("critic loss (last logged)", "critic_loss", "{:.3g}"),
    ("average hull velocity, last 100 episodes (m/s)", "mean_velocity_last100", "{:.2f}"),
    ("maximum hull velocity (m/s)", "max_velocity", "{:.2f}"),
    ("time taken (training minutes)", "train_minutes", "{:.0f} min"),
    ("training episodes", "episodes", "{:,}"),
    ("env steps", "timesteps", "{:,}"),
    ("final deterministic return (100 episodes)", "final_mean_return", "{:+.1f}"),
]


def per_run(rows: list[dict], key: str, fmt: str) -> str:
    values = [row.get(key) for row in rows]
    return " / ".join("—" if value is None else fmt.format(value) for value in values) or "—"


def table(paper: int, replicated: pathlib.Path, tuned: pathlib.Path | None) -> str:
    """The markdown table: figure | paper | replicated (per seed) | tuned HMFP (per seed)."""
    replicated_rows = [row for row in run_rows(replicated) if row["algo"] == "hmfp"]
    tuned_rows = [row for row in run_rows(tuned) if row["algo"] == "hmfp"] if tuned else []
    names = " / ".join(row["run"].split("_")[-1] for row in replicated_rows)
    header = f"| figure | paper (table {paper}) | replicated ({names}) |"
    rule = "| --- | --- | --- |"
    if tuned_rows:
        header += f" tuned HMFP ({' / '.join(row['run'].split('_')[-1] for row in tuned_rows)}) |"
        rule += " --- |"
    lines = [header, rule]
    for label, key, fmt in ROWS:
        line = f"| {label} | {PAPER[paper].get(key, '—')} | {per_run(replicated_rows, key, fmt)} |"
        if tuned_rows:
            line += f" {per_run(tuned_rows, key, fmt)} |"
        lines.append(line)
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--paper-table", type=int, choices=sorted(PAPER), required=True)
    parser.add_argument("--replicated", type=pathlib.Path, required=True, help="benchmark folder of the paper config")
    parser.add_argument("--tuned", type=pathlib.Path, default=None, help="benchmark folder of the tuned config")
    args = parser.parse_args()
    print(table(args.paper_table, args.replicated, args.tuned))


if __name__ == "__main__":
    main()
