"""sb3-hmfp: the HMFP hybrid PPO + DDPG algorithm as a Stable-Baselines3 plugin."""

from importlib.metadata import PackageNotFoundError, version

from sb3_hmfp.hmfp import HMFP, CnnPolicy, HMFPPolicy, MlpPolicy, MultiInputPolicy

try:
    __version__ = version("sb3-hmfp")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = ["HMFP", "CnnPolicy", "HMFPPolicy", "MlpPolicy", "MultiInputPolicy", "__version__"]
