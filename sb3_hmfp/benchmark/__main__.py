"""
Run a side-by-side benchmark, or rebuild its report from saved results.

    python -m sb3_hmfp.benchmark --env Pendulum-v1 --algos hmfp ppo ddpg --seeds 0 1 2 --n-timesteps 20000 \\
        --output benchmarks/results/pendulum --n-jobs 2
    python -m sb3_hmfp.benchmark report benchmarks/results/pendulum

The same run command started again resumes unfinished runs from their last checkpoint and skips
finished ones; a larger ``--n-timesteps`` extends finished runs (not those that ended on their
``--max-episodes``, which is part of the protocol of a folder, as ``--eval-freq`` is).

On several machines, every worker runs the same command with ``--storage URL --study-name NAME``
(an Optuna journal file or database shared by all): each run goes to one worker. Then
``report FOLDER --storage URL --study-name NAME`` gathers every worker's results into FOLDER.
"""

import argparse
import sys

from sb3_hmfp.benchmark.distributed import gather, run_worker
from sb3_hmfp.benchmark.report import write_report
from sb3_hmfp.benchmark.suite import make_specs, run_suite
from sb3_hmfp.checks import check_output_folder, check_positive
from sb3_hmfp.zoo.cli import UsageError, check_storage, hide_password, move_password_to_environment


def _study_name(name: str | None) -> str:
    if not name:
        raise UsageError("--storage needs --study-name (the same on every worker)")
    return name


def run_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m sb3_hmfp.benchmark", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", required=True, help="Gymnasium environment id")
    parser.add_argument("--algos", nargs="+", default=["hmfp", "ppo", "ddpg"], help="rl-zoo algorithm names")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--n-timesteps", type=int, required=True, help="training budget per run, in env steps")
    parser.add_argument("--max-episodes", type=int, default=None, help="also stop each run after this many training episodes")
    budget = "also stop each run after this many minutes of training (evaluations and checkpoints not counted)"
    parser.add_argument("--time-budget", type=float, default=None, help=budget)
    parser.add_argument("--eval-freq", type=int, default=25_000, help="evaluate and checkpoint every N env steps")
    every = "also evaluate and checkpoint every M minutes of training (for the equal-compute report)"
    parser.add_argument("--eval-minutes", type=float, default=None, help=every)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--final-eval-episodes", type=int, default=100)
    parser.add_argument("--eval-envs", type=int, default=10, help="evaluation envs stepped together (faster evaluations)")
    parser.add_argument("--threshold", type=float, default=None, help="return for time-to-threshold (default per env)")
    parser.add_argument("--n-jobs", type=int, default=1, help="parallel runs (--torch-threads each)")
    threads = "torch threads per run (default 1: these small networks gain little from a second)"
    parser.add_argument("--torch-threads", type=int, default=1, help=threads)
    parser.add_argument("--output", default=None, help="results folder (default: benchmarks/results/<env>)")
    parser.add_argument("--refresh", type=float, default=30.0, help="seconds between progress displays")
    parser.add_argument("--hmfp-config", default=None, help="HMFP's yml config (default: hyperparams/hmfp.yml)")
    parser.add_argument("--storage", default=None, help="Optuna storage shared by workers on several machines")
    parser.add_argument("--study-name", default=None, help="the benchmark's study on --storage")
    artifacts = "folder every worker can reach, for the runs' files (default: <journal>.artifacts beside a journal)"
    parser.add_argument("--artifacts", default=None, help=artifacts)
    return parser


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["report"]:
            parser = argparse.ArgumentParser(prog="python -m sb3_hmfp.benchmark report")
            parser.add_argument("folder")
            parser.add_argument("--storage", default=None, help="gather the runs of a distributed benchmark first")
            parser.add_argument("--study-name", default=None)
            parser.add_argument("--artifacts", default=None, help="the workers' artifact folder (default: beside a journal)")
            args = parser.parse_args(argv[1:])
            if args.storage:
                check_storage(args.storage)
                gather(args.folder, move_password_to_environment(args.storage), _study_name(args.study_name), args.artifacts)
            print(write_report(args.folder))
            return
        args = run_parser().parse_args(argv)
        options = {name: getattr(args, name) for name in ("max_episodes", "time_budget", "eval_minutes", "eval_envs")}
        protocol = (args.n_timesteps, args.eval_freq, args.eval_episodes, args.final_eval_episodes, args.threshold)
        specs = make_specs(args.env, args.algos, args.seeds, *protocol, args.hmfp_config, **options)
        output = args.output or f"benchmarks/results/{args.env}"
        check_output_folder("--output", output)
        check_positive("--torch-threads", args.torch_threads, allow_none=False)
        command = "python -m sb3_hmfp.benchmark " + " ".join(hide_password(arg) if "://" in arg else arg for arg in argv)
        if args.storage:
            check_storage(args.storage)
            storage = move_password_to_environment(args.storage) if "://" in args.storage else args.storage
            ran = run_worker(
                output,
                specs,
                storage,
                _study_name(args.study_name),
                command=command,
                artifacts=args.artifacts,
                torch_threads=args.torch_threads,
            )
            gather_command = f"report {output} --storage {hide_password(args.storage)} --study-name {args.study_name}"
            gather_command += f" --artifacts {args.artifacts}" if args.artifacts else ""
            print(f"This worker ran {ran} run(s); gather them all with: python -m sb3_hmfp.benchmark {gather_command}")
            return
        run_suite(
            output, specs, n_jobs=args.n_jobs, command=command, refresh_seconds=args.refresh, torch_threads=args.torch_threads
        )
        print(write_report(output))
    except (UsageError, FileNotFoundError) as error:
        raise SystemExit(f"error: {error}") from None
    except KeyboardInterrupt:
        raise SystemExit("interrupted: run the same command again to resume each run from its newest checkpoint") from None


if __name__ == "__main__":
    main()
