"""
How far does one off-policy (DPG) phase move the actor, against how far PPO's clipped epochs move it?

    python benchmarks/dpg_phase_kl.py --seed 0 --n-timesteps 80000

Trains HMFP with the shipped ``BipedalWalker-v3`` entry and a negligible trust-region coefficient
(``off_policy_kl_coef=1e-9``: the KL is measured, not penalised), and after every rollout records the
off-policy phase's mean KL from the policy that began it (``train/off_policy_kl``) beside PPO's approximate KL
(``train/approx_kl``) and the Gaussian's mean std. Writes ``benchmarks/results/dpg_phase_kl_BipedalWalker-v3.json``.
"""

import argparse
import json
import pathlib

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_hmfp import HMFP
from sb3_hmfp.config import load_entry, make_envs, normalize_kwargs, to_hmfp_kwargs

ENV_ID = "BipedalWalker-v3"


class PhaseKL(BaseCallback):
    """After every update (at the next rollout's start), the logged KLs of the update just done."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[dict] = []

    def _on_rollout_start(self) -> None:
        values = self.model.logger.name_to_value
        if "train/off_policy_kl" in values:
            self.rows.append(
                {
                    "timesteps": int(self.num_timesteps),
                    "off_policy_kl": float(values["train/off_policy_kl"]),
                    "ppo_approx_kl": float(values["train/approx_kl"]),
                    "std": float(th.exp(self.model.policy.log_std.detach()).mean()),
                }
            )

    def _on_step(self) -> bool:
        return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-timesteps", type=int, default=80_000)
    parser.add_argument("--output", type=pathlib.Path, default=pathlib.Path(f"benchmarks/results/dpg_phase_kl_{ENV_ID}.json"))
    args = parser.parse_args()
    th.set_num_threads(1)
    entry = load_entry(ENV_ID)
    env = make_envs(ENV_ID, entry["n_envs"], args.seed, normalize_kwargs(entry), training=True)
    model = HMFP(entry["policy"], env, seed=args.seed, **dict(to_hmfp_kwargs(entry), off_policy_kl_coef=1e-9))
    probe = PhaseKL()
    model.learn(args.n_timesteps, callback=probe)
    rows = probe.rows
    summary = {
        "command": f"python benchmarks/dpg_phase_kl.py --seed {args.seed} --n-timesteps {args.n_timesteps}",
        "phases": len(rows),
        "off_policy_kl_median": float(np.median([r["off_policy_kl"] for r in rows])),
        "off_policy_kl_range": [min(r["off_policy_kl"] for r in rows), max(r["off_policy_kl"] for r in rows)],
        "ppo_approx_kl_median": float(np.median([r["ppo_approx_kl"] for r in rows])),
        "ppo_approx_kl_range": [min(r["ppo_approx_kl"] for r in rows), max(r["ppo_approx_kl"] for r in rows)],
        "rows": rows,
    }
    args.output.write_text(json.dumps(summary, indent=1) + "\n")
    print(
        f"{len(rows)} phases: off-policy phase KL median {summary['off_policy_kl_median']:.4f} "
        f"(range {summary['off_policy_kl_range'][0]:.4f}-{summary['off_policy_kl_range'][1]:.4f}); PPO approx_kl "
        f"median {summary['ppo_approx_kl_median']:.4f} (range {summary['ppo_approx_kl_range'][0]:.4f}-"
        f"{summary['ppo_approx_kl_range'][1]:.4f})"
    )


if __name__ == "__main__":
    main()
