"""Side-by-side benchmarks of HMFP and SB3's PPO, DDPG, TD3, SAC under one protocol (``docs/guide/benchmark.md``)."""

from sb3_hmfp.benchmark.report import write_report
from sb3_hmfp.benchmark.suite import make_specs, run_suite
from sb3_hmfp.run import RunSpec, train_run

__all__ = ["RunSpec", "make_specs", "run_suite", "train_run", "write_report"]
