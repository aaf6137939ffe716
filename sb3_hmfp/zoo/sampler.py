"""The Optuna search space of HMFP, in rl-zoo's sampler/converter convention."""

import math
from typing import Any

import optuna
from torch import nn

NET_ARCHS = {
    "small": dict(pi=[64, 64], vf=[64, 64], qf=[256, 256]),
    "medium": dict(pi=[128, 128], vf=[128, 128], qf=[256, 256]),
    "large": dict(pi=[256, 256], vf=[256, 256], qf=[400, 300]),
}
ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}
#: The trust region on the DPG step starts from this coefficient and adapts it toward the sampled target KL.
TRUST_REGION_START_COEF = 10.0


def convert_hmfp_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """
    Turn the raw values of a trial (``trial.params``) into HMFP keyword arguments. rl-zoo calls it
    again on a stored trial (``--trial-id``), so it depends on the trial's values only.
    """
    params = dict(sampled_params)
    hyperparams: dict[str, Any] = {
        "gamma": 1 - params.pop("one_minus_gamma"),
        "gae_lambda": 1 - params.pop("one_minus_gae_lambda"),
        "n_steps": 2 ** params.pop("n_steps_pow"),
        "batch_size": 2 ** params.pop("batch_size_pow"),
        "off_policy_batch_size": 2 ** params.pop("off_policy_batch_size_pow"),
        "policy_kwargs": {
            "net_arch": NET_ARCHS[params.pop("net_arch")],
            "activation_fn": ACTIVATIONS[params.pop("activation_fn")],
        },
    }
    # Spaces of older studies have none of these: their trials convert as before (no trust region, plain critics
    # with one Q-value each, predict with the policy itself).
    target_kl = params.pop("dpg_target_kl", 0.0)
    if target_kl > 0:  # 0: no trust region on the DPG step
        hyperparams["dpg_kl_coef"] = TRUST_REGION_START_COEF
        hyperparams["dpg_target_kl"] = target_kl
    if params.pop("critic_layer_norm", False):
        hyperparams["policy_kwargs"]["critic_layer_norm"] = True
    n_quantiles = params.pop("n_quantiles", 0)
    if n_quantiles:  # 0: one Q-value per network (and no top quantiles to drop)
        hyperparams["policy_kwargs"]["n_quantiles"] = n_quantiles
    averaged_policy_tau = params.pop("averaged_policy_tau", 0.0)
    if averaged_policy_tau > 0:  # 0: predict acts with the policy itself
        hyperparams["averaged_policy_tau"] = averaged_policy_tau
    hyperparams.update(params)
    return hyperparams


def sample_hmfp_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """
    Sample HMFP hyperparameters: the PPO part, the off-policy part, the trust region on the DPG step (a target KL,
    from a coefficient of :data:`TRUST_REGION_START_COEF`, or none), LayerNorm critics, the Q target's discount
    (``off_policy_gamma``: PPO's ``gamma`` or rl-zoo's off-policy 0.98), acting with an average of the policy's
    weights (``averaged_policy_tau``, or none) and a distributional critic as TQC's (``n_quantiles``, with how many of
    each network's top quantiles the Q target drops, or none). Every sampled config is valid: the PPO minibatch
    never exceeds ``n_steps * n_envs`` (its range depends on the sampled ``n_steps``).

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused: HMFP explores with its Gaussian policy)
    :param n_envs: number of training environments
    :param additional_args: rl-zoo's extra arguments (unused)
    :return: HMFP keyword arguments
    """
    n_steps_pow = trial.suggest_int("n_steps_pow", 6, 11)
    max_batch_pow = min(9, n_steps_pow + int(math.log2(max(n_envs, 1))))
    batch_size_pow = trial.suggest_int("batch_size_pow", 5, max(5, max_batch_pow))
    sampled = {
        "n_steps_pow": n_steps_pow,
        "batch_size_pow": min(batch_size_pow, max_batch_pow),
        "n_epochs": trial.suggest_categorical("n_epochs", [1, 5, 10, 20]),
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.0001, 0.03, log=True),
        "one_minus_gae_lambda": trial.suggest_float("one_minus_gae_lambda", 0.001, 0.1, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 0.01, log=True),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 2e-3, log=True),
        "actor_learning_rate": trial.suggest_float("actor_learning_rate", 1e-5, 1e-3, log=True),
        "critic_learning_rate": trial.suggest_float("critic_learning_rate", 1e-4, 3e-3, log=True),
        "net_arch": trial.suggest_categorical("net_arch", list(NET_ARCHS)),
        "activation_fn": trial.suggest_categorical("activation_fn", list(ACTIVATIONS)),
        "n_off_policy_updates": trial.suggest_categorical("n_off_policy_updates", [0, 16, 64, 256, 512]),
        "off_policy_batch_size_pow": trial.suggest_int("off_policy_batch_size_pow", 6, 8),
        "tau": trial.suggest_float("tau", 0.001, 0.05, log=True),
        "learning_starts": trial.suggest_categorical("learning_starts", [0, 1000, 10000]),
        "n_critics": trial.suggest_categorical("n_critics", [1, 2]),
        "policy_delay": trial.suggest_categorical("policy_delay", [1, 2]),
        "target_policy_noise": trial.suggest_categorical("target_policy_noise", [0.0, 0.1, 0.2]),
        "dpg_weight": trial.suggest_float("dpg_weight", 0.05, 1.0, log=True),
        # The trust region on the DPG step (0: none) and LayerNorm in the Q-networks.
        "dpg_target_kl": trial.suggest_categorical("dpg_target_kl", [0.0, 0.01, 0.02, 0.05]),
        "critic_layer_norm": trial.suggest_categorical("critic_layer_norm", [False, True]),
        # The Q target's discount (None: PPO's gamma) and the average of the policy that predict acts with (0: none).
        "off_policy_gamma": trial.suggest_categorical("off_policy_gamma", [None, 0.98]),
        "averaged_policy_tau": trial.suggest_categorical("averaged_policy_tau", [0.0, 0.05, 0.1, 0.2]),
        # A distributional critic (0: one Q-value per network), with TQC's choice of dropped top quantiles.
        "n_quantiles": trial.suggest_categorical("n_quantiles", [0, 25]),
    }
    if sampled["n_quantiles"]:
        drop = trial.suggest_categorical("top_quantiles_to_drop_per_net", [0, 2, 5])
        sampled["top_quantiles_to_drop_per_net"] = drop
    hyperparams = convert_hmfp_params(sampled)
    for name in ("gamma", "n_steps", "batch_size", "off_policy_batch_size"):
        trial.set_user_attr(name, hyperparams[name])
    return hyperparams
