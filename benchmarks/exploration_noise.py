"""
The size of a saved HMFP model's exploration noise: the std of its action distribution, per action dimension, at the
states its deterministic policy visits. For a Gaussian policy that is exp(log_std), the same at every state; for gSDE
(``use_sde``) it is sqrt(latent² · exp(log_std)²), which grows with the latent's norm, so its size is only known
along a trajectory::

    python benchmarks/exploration_noise.py --env BipedalWalkerHardcore-v3 --steps 2000 \\
        --model RUN/best/best_model.zip --stats RUN/best/vecnormalize.pkl --output noise.json

Without ``--model`` and ``--stats`` it measures the shipped walker (``sb3_hmfp/data/walker``). The noise is the
training policy's, the one rollouts sample from, also where evaluation acts with an averaged policy.
"""

import numpy as np


def noise_std_along_trajectory(model, env, steps: int) -> np.ndarray:
    """
    The std of ``model``'s action distribution at each of ``steps`` states its deterministic policy visits on
    ``env`` (episodes restart as the VecEnv resets them).

    :param model: a loaded HMFP model
    :param env: a VecEnv of one env, normalised as the model was trained
    :param steps: how many states
    :return: array of shape (steps, action dimensions)
    """
    import torch as th

    obs = env.reset()
    stds = []
    for _ in range(steps):
        with th.no_grad():
            obs_tensor, _ = model.policy.obs_to_tensor(obs)
            stds.append(model.policy.get_distribution(obs_tensor).distribution.stddev.cpu().numpy()[0])
        action, _ = model.predict(obs, deterministic=True)
        obs, _, _, _ = env.step(action)
    return np.asarray(stds)


def main(argv: list[str] | None = None) -> dict:
    from sb3_hmfp.pretrained import load_agent, parse_saved_model_args, saved_model_parser, write_result

    parser = saved_model_parser(__doc__)
    parser.add_argument("--steps", type=int, default=2000, help="how many states of the deterministic policy")
    parser.add_argument("--seed", type=int, default=0, help="env seed")
    args = parse_saved_model_args(parser, argv)
    if args.steps < 1:
        parser.error(f"--steps must be at least 1, got {args.steps}")
    model, env = load_agent(env_id=args.env, seed=args.seed, model_path=args.model, stats_path=args.stats)
    stds = noise_std_along_trajectory(model, env, args.steps)
    env.close()
    result = {
        "env_id": args.env,
        "model": str(args.model or "shipped walker"),
        "use_sde": bool(model.use_sde),
        "steps": args.steps,
        "seed": args.seed,
        "median_std": float(np.median(stds)),
        "median_std_per_action": np.median(stds, axis=0).tolist(),
        "std_percentiles_5_95": np.percentile(stds, [5, 95]).tolist(),
    }
    print(
        f"{args.env}, {result['model']}: exploration noise std median {result['median_std']:.3f}"
        f" (5th-95th percentile {result['std_percentiles_5_95'][0]:.3f}-{result['std_percentiles_5_95'][1]:.3f})"
        f" over {args.steps} states"
    )
    write_result(args.output, result)
    return result


if __name__ == "__main__":
    main()
