"""
The trained BipedalWalker-v3 agent shipped with the package: evaluate it with no training, or draw it.

    python -m sb3_hmfp.pretrained --episodes 100          # prints the 100-episode mean return
    python -m sb3_hmfp.pretrained --frames walker.png --gif walker.gif   # headless pictures of it walking
"""

import argparse
import os
import pathlib

import numpy as np

#: Where the shipped agent lives: the model zip and its VecNormalize statistics.
AGENT_DIR = pathlib.Path(__file__).resolve().parent / "data" / "walker"


def frozen_statistics(stats_path: str | pathlib.Path, env):
    """
    ``env`` (a VecEnv, or a VecNormalize whose own statistics are dropped) wrapped in the ``VecNormalize``
    statistics saved at ``stats_path``, frozen for evaluation: not updated, rewards not normalised. The one
    loader of a saved model's statistics, for the shipped agent and for the benchmark's best models.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    env = VecNormalize.load(str(stats_path), env.venv if isinstance(env, VecNormalize) else env)
    env.training, env.norm_reward = False, False
    return env


def load_agent(
    env_id: str = "BipedalWalker-v3",
    seed: int = 0,
    render_mode: str | None = None,
    model_path: str | pathlib.Path | None = None,
    stats_path: str | pathlib.Path | None = None,
):
    """
    The shipped model (or another saved HMFP model) and an evaluation env with its normalisation
    statistics (frozen).

    :param env_id: the env to evaluate it on
    :param seed: the evaluation env's seed
    :param render_mode: Gymnasium's render mode, for pictures
    :param model_path: a saved HMFP model (default: the shipped walker)
    :param stats_path: its ``VecNormalize`` statistics (default: the shipped walker's)
    :return: (model, VecNormalize-wrapped DummyVecEnv of one env)
    """
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from sb3_hmfp import HMFP

    env = DummyVecEnv([lambda: Monitor(gym.make(env_id, render_mode=render_mode))])
    env.seed(seed)
    env = frozen_statistics(stats_path or AGENT_DIR / "vecnormalize.pkl", env)
    return HMFP.load(model_path or AGENT_DIR / "hmfp_walker.zip", env=env, device="cpu"), env


def saved_model_parser(description: str) -> argparse.ArgumentParser:
    """
    A command-line parser for a tool that loads the shipped agent or another saved model with ``load_agent``:
    ``--env``, ``--model``, ``--stats`` (checked by ``parse_saved_model_args``) and ``--output`` (a JSON file,
    written by ``write_result``). The tool adds its own arguments.

    :param description: the tool's help text
    """
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BipedalWalker-v3")
    parser.add_argument("--model", type=pathlib.Path, help="saved model (default: the shipped walker)")
    parser.add_argument("--stats", type=pathlib.Path, help="its vecnormalize.pkl (default: the shipped walker's)")
    parser.add_argument("--output", type=pathlib.Path, help="write the result here as JSON")
    return parser


def parse_saved_model_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """
    ``parser``'s arguments, with ``--model`` and ``--stats`` refused in one line unless both are given (a model needs
    the statistics it was trained with) or neither, and unless each given file exists.
    """
    args = parser.parse_args(argv)
    if (args.model is None) != (args.stats is None):
        parser.error("--model and --stats go together (a model needs the statistics it was trained with)")
    for path in (args.model, args.stats):
        if path is not None and not path.is_file():
            parser.error(f"{path} does not exist")
    return args


def write_result(path: pathlib.Path | None, result: dict) -> None:
    """Write ``result`` as JSON to ``path`` (its folder made if need be); nothing when ``path`` is None."""
    import json

    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=1))


def episode_returns(episodes: int = 100, seed: int = 0, **agent) -> list[float]:
    """
    Deterministic returns of ``episodes`` episodes of the shipped agent, or of the model ``agent`` names.

    :param episodes: how many episodes
    :param seed: the evaluation env's seed
    :param agent: ``load_agent``'s ``env_id``, ``model_path`` and ``stats_path``
    """
    from stable_baselines3.common.evaluation import evaluate_policy

    model, env = load_agent(seed=seed, **agent)
    returns, _ = evaluate_policy(model, env, n_eval_episodes=episodes, deterministic=True, return_episode_rewards=True)
    env.close()
    return [float(r) for r in returns]


def evaluate(episodes: int = 100, seed: int = 0) -> tuple[float, float]:
    """Mean and std of the deterministic return of the shipped agent over ``episodes`` episodes."""
    returns = episode_returns(episodes, seed)
    return float(np.mean(returns)), float(np.std(returns))


def record_frames(max_steps: int = 600, every: int = 6, seed: int = 0) -> list[np.ndarray]:
    """Frames (``rgb_array``, no display needed) of one deterministic episode, one every ``every`` steps."""
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    model, env = load_agent(seed=seed, render_mode="rgb_array")
    obs, frames = env.reset(), []
    for step in range(max_steps):
        if step % every == 0:
            frames.append(env.envs[0].render())
        action, _ = model.predict(obs, deterministic=True)
        obs, _, dones, _ = env.step(action)
        if dones[0]:
            break
    env.close()
    return frames


def save_strip(frames: list[np.ndarray], path: str | pathlib.Path, n_frames: int = 6) -> None:
    """A horizontal strip of ``n_frames`` evenly spaced frames, as a PNG."""
    from PIL import Image

    picks = [frames[i] for i in np.linspace(0, len(frames) - 1, n_frames).astype(int)]
    # The camera keeps the hull at a fifth of the width (x = 120 px): keep the walker and the ground near it.
    Image.fromarray(np.concatenate([frame[120:360, 20:320] for frame in picks], axis=1)).save(path)


def save_gif(frames: list[np.ndarray], path: str | pathlib.Path, scale: float = 0.5) -> None:
    """An animated GIF of the frames, downscaled (a few hundred KB)."""
    from PIL import Image

    images = [Image.fromarray(frame) for frame in frames]
    size = (int(images[0].width * scale), int(images[0].height * scale))
    images = [image.resize(size) for image in images]
    images[0].save(path, save_all=True, append_images=images[1:], duration=120, loop=0, optimize=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100, help="evaluation episodes (0: no evaluation)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frames", default=None, help="write a PNG strip of frames here")
    parser.add_argument("--gif", default=None, help="write an animated GIF here")
    args = parser.parse_args(argv)
    if args.episodes < 0:
        raise SystemExit(f"error: --episodes must be 0 or more, got {args.episodes}")
    if args.episodes == 0 and not (args.frames or args.gif):
        raise SystemExit("error: nothing to do: --episodes 0 evaluates nothing, and neither --frames nor --gif is given")
    for flag, path in (("--frames", args.frames), ("--gif", args.gif)):
        if path is not None:  # checked before the episode is rendered, not after
            folder = pathlib.Path(path).resolve().parent
            if not folder.is_dir() or not os.access(folder, os.W_OK):
                raise SystemExit(f"error: {flag} {path}: the folder {folder} does not exist or cannot be written to")
    if args.episodes > 0:
        mean, std = evaluate(args.episodes, args.seed)
        print(f"Shipped HMFP walker on BipedalWalker-v3: mean return {mean:.1f} +/- {std:.1f} over {args.episodes} episodes")
    if args.frames or args.gif:
        frames = record_frames(seed=args.seed)
        if args.frames:
            save_strip(frames, args.frames)
        if args.gif:
            save_gif(frames, args.gif)


if __name__ == "__main__":
    main()
