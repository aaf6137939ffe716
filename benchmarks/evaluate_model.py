"""
Deterministic evaluation of a saved HMFP model with its VecNormalize statistics, for runs the benchmark did
not finish (its final evaluation comes only at the end of a run's budget) and for the shipped walker on
another env::

    python benchmarks/evaluate_model.py --env BipedalWalkerHardcore-v3 --episodes 100 \\
        --model RUN/best/best_model.zip --stats RUN/best/vecnormalize.pkl --output eval.json

Without ``--model`` and ``--stats`` it evaluates the shipped walker (``sb3_hmfp/data/walker``).
"""

import argparse
import json
import pathlib

import numpy as np


def main(argv: list[str] | None = None) -> dict:
    from sb3_hmfp.pretrained import episode_returns

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BipedalWalker-v3")
    parser.add_argument("--model", type=pathlib.Path, help="saved model (default: the shipped walker)")
    parser.add_argument("--stats", type=pathlib.Path, help="its vecnormalize.pkl (default: the shipped walker's)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=20_000, help="evaluation env seed")
    parser.add_argument("--output", type=pathlib.Path, help="write the result here as JSON")
    args = parser.parse_args(argv)
    if (args.model is None) != (args.stats is None):
        parser.error("--model and --stats go together (a model needs the statistics it was trained with)")
    for path in (args.model, args.stats):
        if path is not None and not path.is_file():
            parser.error(f"{path} does not exist")
    returns = episode_returns(args.episodes, args.seed, env_id=args.env, model_path=args.model, stats_path=args.stats)
    result = {
        "env_id": args.env,
        "model": str(args.model or "shipped walker"),
        "episodes": args.episodes,
        "seed": args.seed,
        "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)),
        "returns": returns,
    }
    print(
        f"{args.env}, {result['model']}: {result['mean_return']:.1f} ± {result['std_return']:.1f}"
        f" over {args.episodes} episodes"
    )
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
