"""
Deterministic evaluation of a saved HMFP model with its VecNormalize statistics, for runs the benchmark did
not finish (its final evaluation comes only at the end of a run's budget) and for the shipped walker on
another env::

    python benchmarks/evaluate_model.py --env BipedalWalkerHardcore-v3 --episodes 100 \\
        --model RUN/best/best_model.zip --stats RUN/best/vecnormalize.pkl --output eval.json

Without ``--model`` and ``--stats`` it evaluates the shipped walker (``sb3_hmfp/data/walker``).
"""

import numpy as np


def main(argv: list[str] | None = None) -> dict:
    from sb3_hmfp.pretrained import episode_returns, parse_saved_model_args, saved_model_parser, write_result

    parser = saved_model_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=20_000, help="evaluation env seed")
    args = parse_saved_model_args(parser, argv)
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
    write_result(args.output, result)
    return result


if __name__ == "__main__":
    main()
