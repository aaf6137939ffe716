"""
HMFP inside rl-baselines3-zoo: registration into rl-zoo's own tables (``ALGOS``, samplers,
converters), and :class:`~sb3_hmfp.zoo.experiment.ZooExperiment`, rl-zoo's ``ExperimentManager`` as every entry
point builds its runs with, so that rl-zoo's callbacks and Optuna machinery run HMFP unchanged.
"""

from sb3_hmfp.zoo.registration import register

__all__ = ["register"]
