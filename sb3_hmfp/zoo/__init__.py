"""
HMFP inside rl-baselines3-zoo: registration into rl-zoo's own tables (``ALGOS``, samplers,
converters), so its ``ExperimentManager``, callbacks and Optuna machinery run HMFP unchanged.
"""

from sb3_hmfp.zoo.registration import register

__all__ = ["register"]
