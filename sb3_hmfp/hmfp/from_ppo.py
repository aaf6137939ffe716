"""``HMFP.from_ppo``: a trained PPO model continued as HMFP, its actor, value head and statistics carried over."""

import pathlib
from typing import TYPE_CHECKING, Any, TypeVar

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import VecNormalize

if TYPE_CHECKING:
    from sb3_hmfp.hmfp.hmfp import HMFP

SelfHMFP = TypeVar("SelfHMFP", bound="HMFP")

#: How many off-policy phases of critic-only updates a new critic gets before it steers the actor.
FROM_PPO_WARMUP_PHASES = 25

#: PPO's hyperparameters that ``from_ppo`` carries over (unless given again).
PPO_HYPERPARAMETERS = (
    "learning_rate",
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "clip_range",
    "clip_range_vf",
    "normalize_advantage",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "use_sde",
    "sde_sample_freq",
    "target_kl",
    "rollout_buffer_class",
    "rollout_buffer_kwargs",
    "stats_window_size",
)


def from_ppo(
    cls: type[SelfHMFP],
    ppo: PPO | str | pathlib.Path,
    env: GymEnv | None = None,
    vec_normalize: str | pathlib.Path | None = None,
    device: th.device | str = "auto",
    **hmfp_kwargs: Any,
) -> SelfHMFP:
    """
    Continue a trained PPO model as HMFP: its actor, value head, ``log_std``, PPO optimiser, hyperparameters,
    step count and VecNormalize statistics are carried over; the Q-critic, its targets and the replay buffer
    are new (the off-policy updates start once the buffer holds ``learning_starts`` transitions). A newborn
    critic would steer the trained actor wrongly, so the critic warms up first: unless given,
    ``critic_warmup_updates`` is ``FROM_PPO_WARMUP_PHASES`` off-policy phases (``n_off_policy_updates`` each).

    :param cls: the HMFP class to build
    :param ppo: a ``PPO`` model, or the path of one saved with ``save``
    :param env: the environment to go on with (None: the PPO model's own, VecNormalize included; a model
        loaded from a path needs one to train)
    :param vec_normalize: a ``VecNormalize`` statistics file (``vecnormalize.pkl``) to wrap ``env`` in, for a
        PPO model trained with normalisation and loaded from a path
    :param device: device of the HMFP model
    :param hmfp_kwargs: HMFP's own hyperparameters (``n_off_policy_updates``, ``critic_learning_rate``...),
        and any PPO hyperparameter to change; a ``policy_kwargs`` given here is added to the PPO model's (e.g.
        ``dict(n_quantiles=25)`` for TQC's critic, or ``dict(net_arch=dict(qf=[400, 300]))`` for the critic's
        layers: a ``net_arch`` dict without ``pi`` or ``vf`` keeps PPO's, whose weights need them)
    :return: the HMFP model; ``learn(..., reset_num_timesteps=False)`` continues PPO's step count
    """
    from sb3_hmfp.hmfp.hmfp import HMFP

    if not isinstance(ppo, PPO):
        ppo = PPO.load(ppo, device="cpu")
    if isinstance(ppo, HMFP):
        raise ValueError("from_ppo takes a PPO model; this one is already HMFP")
    if env is None:
        env = ppo.get_env()
    if vec_normalize is not None:
        if env is None:
            raise ValueError("from_ppo: vec_normalize needs an env to wrap")
        env = VecNormalize.load(str(vec_normalize), env if not isinstance(env, VecNormalize) else env.venv)
    if env is not None:  # as PPO.load checks an env against the saved spaces
        env = HMFP._wrap_env(env, verbose=0)
        check_for_correct_spaces(env, ppo.observation_space, ppo.action_space)
    kwargs = {name: getattr(ppo, name) for name in PPO_HYPERPARAMETERS if hasattr(ppo, name)}
    policy_kwargs = dict(ppo.policy_kwargs)
    # Same architecture as PPO's, so that its weights fit: one features extractor if PPO shared one.
    policy_kwargs.setdefault("share_features_extractor", ppo.policy.share_features_extractor)
    given = dict(hmfp_kwargs.pop("policy_kwargs", None) or {})
    if isinstance(given.get("net_arch"), dict):  # e.g. dict(qf=[400, 300]): PPO's actor and value networks kept
        own_arch = ppo.policy.net_arch
        given["net_arch"] = {
            **(own_arch if isinstance(own_arch, dict) else dict(pi=own_arch, vf=own_arch)),
            **given["net_arch"],
        }
    policy_kwargs.update(given)
    kwargs["policy_kwargs"] = policy_kwargs
    kwargs.update(hmfp_kwargs)
    if env is not None:
        model = cls(type(ppo.policy), env, device=device, **kwargs)
    else:  # no env to go on with yet: HMFP for PPO's spaces, ``set_env`` before ``learn``
        model = cls(type(ppo.policy), None, device=device, _init_setup_model=False, **kwargs)  # type: ignore[arg-type]
        model.observation_space, model.action_space, model.n_envs = ppo.observation_space, ppo.action_space, ppo.n_envs
        model._setup_model()
    own = model.policy.state_dict()
    resized = [
        f"{key}: PPO's {tuple(value.shape)}, HMFP's {tuple(own[key].shape)}"
        for key, value in ppo.policy.state_dict().items()
        if key in own and value.shape != own[key].shape
    ]
    if resized:  # e.g. a policy_kwargs whose net_arch is not PPO's
        raise ValueError(
            f"from_ppo: the PPO policy's weights do not fit HMFP's policy ({len(resized)} of another shape, "
            f"first {resized[0]}): a net_arch or env whose spaces are not PPO's"
        )
    missing, unexpected = model.policy.load_state_dict(ppo.policy.state_dict(), strict=False)
    if unexpected or any(not key.startswith(("critic", "actor_target")) for key in missing):
        raise ValueError(
            "from_ppo: the PPO policy's weights do not fit HMFP's policy "
            f"(missing: {[k for k in missing if not k.startswith(('critic', 'actor_target'))]}, unexpected: {unexpected})"
        )
    if "critic_warmup_updates" not in hmfp_kwargs:
        model.critic_warmup_updates = FROM_PPO_WARMUP_PHASES * model.n_off_policy_updates
    model.policy.actor_target.load_state_dict(model.policy._online_deterministic_actor().state_dict())
    model.policy.optimizer.load_state_dict(ppo.policy.optimizer.state_dict())
    model.num_timesteps = ppo.num_timesteps
    model._n_updates = ppo._n_updates
    model._episode_num = ppo._episode_num
    return model
