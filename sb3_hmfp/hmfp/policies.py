"""Policies for HMFP: SB3's Gaussian actor + value head, plus a Q-critic and target networks."""

import copy
from typing import Any

import torch as th
from gymnasium import spaces
from sb3_contrib.tqc.policies import Critic as QuantileCritic
from stable_baselines3.common.policies import (
    ActorCriticCnnPolicy,
    ActorCriticPolicy,
    ContinuousCritic,
    MultiInputActorCriticPolicy,
)
from stable_baselines3.common.preprocessing import get_action_dim, preprocess_obs
from stable_baselines3.common.torch_layers import (
    BaseFeaturesExtractor,
    CombinedExtractor,
    MlpExtractor,
    NatureCNN,
    create_mlp,
)
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

#: How the Gaussian mean mu_theta(s) is kept inside the action bounds when it is fed to the Q-critic.
MU_BOUNDS = ("clip", "tanh", "none")

#: Default hidden layers of the Q-critic when ``net_arch`` does not name ``qf`` (SB3's DDPG/TD3 default).
DEFAULT_QF_ARCH = [400, 300]


class _BoundedClip(th.autograd.Function):
    """
    Clamp to [-1, 1] in the forward pass; in the backward pass, let the gradient through unless it
    would push an already out-of-bounds value further out (then it is zeroed).

    Inside the bounds this is the identity, so Q's gradient reaches the actor unchanged; outside,
    the gradient can only bring the mean back, never drag it further away (where Q was never fitted).
    """

    @staticmethod
    def forward(ctx: Any, x: th.Tensor) -> th.Tensor:
        ctx.save_for_backward(x)
        return x.clamp(-1.0, 1.0)

    @staticmethod
    def backward(ctx: Any, grad_output: th.Tensor) -> th.Tensor:
        (x,) = ctx.saved_tensors
        # A gradient-descent step moves x by -grad: outward above 1 when grad < 0, below -1 when grad > 0.
        pushes_out = ((x > 1.0) & (grad_output < 0)) | ((x < -1.0) & (grad_output > 0))
        return grad_output.masked_fill(pushes_out, 0.0)


def bound_action(scaled_mean: th.Tensor, mu_bound: str) -> th.Tensor:
    """
    Map the actor's mean, already rescaled so that the action bounds are [-1, 1], into [-1, 1].

    :param scaled_mean: the Gaussian mean in the critic's action scale ([-1, 1] are the bounds)
    :param mu_bound: ``"clip"`` (clamp, gradient blocked only when it pushes further out of bounds),
        ``"tanh"`` (smooth squashing) or ``"none"`` (no bound: Q is queried outside the data)
    :return: the action fed to the critic
    """
    if mu_bound == "clip":
        return _BoundedClip.apply(scaled_mean)
    if mu_bound == "tanh":
        return th.tanh(scaled_mean)
    if mu_bound == "none":
        return scaled_mean
    raise ValueError(f"mu_bound must be one of {MU_BOUNDS}, got {mu_bound!r}")


class DeterministicActor(nn.Module):
    """
    The deterministic part of the Gaussian actor, mu_theta(s): features extractor, policy latent net
    and action mean net. Used as the *target* actor of the off-policy update (paper step 9).

    :param features_extractor: the policy's features extractor
    :param policy_net: the policy branch of the ``MlpExtractor``
    :param action_net: the layer producing the Gaussian mean
    :param normalize_images: whether images are divided by 255
    """

    def __init__(
        self,
        features_extractor: BaseFeaturesExtractor,
        policy_net: nn.Module,
        action_net: nn.Module,
        normalize_images: bool,
    ):
        super().__init__()
        self.features_extractor = features_extractor
        self.policy_net = policy_net
        self.action_net = action_net
        self.normalize_images = normalize_images

    def forward(self, obs: PyTorchObs) -> th.Tensor:
        features = self.features_extractor(
            preprocess_obs(obs, self.features_extractor._observation_space, normalize_images=self.normalize_images)
        )
        return self.action_net(self.policy_net(features))


class ActorLatent(nn.Module):
    """
    The actor branch of any ``mlp_extractor`` (``forward_actor``), as a module: a custom extractor of a user's
    ``ActorCriticPolicy`` need not have a ``policy_net`` attribute. SB3's own ``MlpExtractor`` is not wrapped:
    its ``policy_net`` is used directly, so that the target actor does not copy the value branch.

    :param mlp_extractor: the policy's ``mlp_extractor``
    """

    def __init__(self, mlp_extractor: nn.Module):
        super().__init__()
        self.mlp_extractor = mlp_extractor

    def forward(self, features: th.Tensor) -> th.Tensor:
        return self.mlp_extractor.forward_actor(features)


class HMFPPolicy(ActorCriticPolicy):
    """
    Policy class for HMFP: SB3's ``ActorCriticPolicy`` (Gaussian actor + value head, trained by PPO)
    plus a Q-critic (``ContinuousCritic``, one or more Q-networks), a target critic and a target
    deterministic actor, all trained by the off-policy (DDPG/TD3) update.

    Takes every argument of ``ActorCriticPolicy``, with two additions, and one different default:
    ``share_features_extractor=False``, so that the actor and the value head have features extractors of
    their own (as SB3's TD3 gives its critic one): the DPG step, which moves the actor's features extractor,
    then never moves the value head's features. It only matters for extractors with weights (``CnnPolicy``,
    ``MultiInputPolicy`` with images, a custom ``features_extractor_class``); ``share_features_extractor=True``
    shares one as PPO does, and the DPG step then moves the value head's features too.

    The Q-critic's and the deterministic actor's Adam optimisers take the same ``optimizer_class`` and
    ``optimizer_kwargs`` as PPO's, so by default Adam with ``eps=1e-5`` (SB3's ``ActorCriticPolicy`` default),
    where SB3's TD3 uses Adam's own ``1e-8``: a documented choice, so that one ``optimizer_kwargs`` sets all three
    optimisers; every benchmark result of this package was made with it.

    :param net_arch: as for ``ActorCriticPolicy``; a dict may also name ``qf`` (the critic's hidden
        layers, default ``[400, 300]``); a plain list sets ``pi``, ``vf`` and ``qf`` alike.
    :param n_critics: number of Q-networks (1: DDPG, 2: TD3's clipped double-Q)
    :param critic_activation_fn: activation of the Q-networks (default ``nn.ReLU``, as SB3's TD3)
    :param critic_layer_norm: a ``LayerNorm`` after each hidden layer of the Q-networks, before its activation
        (as DroQ's and SimBa's critics; SB3's ``create_mlp(post_linear_modules=[nn.LayerNorm])``), which bounds
        the critic's features and so its overestimation; False (default): SB3's plain TD3 critic
    :param n_quantiles: Make the critic distributional, as TQC's: each Q-network outputs this many quantiles of
        the return (sb3-contrib's TQC ``Critic``), regressed by the quantile Huber loss to targets whose highest
        quantiles are dropped (the algorithm's ``top_quantiles_to_drop_per_net``), and the DPG step ascends the
        mean of every network's quantiles. None (default): one Q-value per network, the DDPG/TD3 critic
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.Tanh,
        *args: Any,
        n_critics: int = 1,
        critic_activation_fn: type[nn.Module] = nn.ReLU,
        critic_layer_norm: bool = False,
        n_quantiles: int | None = None,
        **kwargs: Any,
    ):
        if not isinstance(action_space, spaces.Box):
            raise ValueError(f"HMFPPolicy needs a Box action space, got {action_space}")
        if n_critics < 1:
            raise ValueError(f"n_critics must be >= 1, got {n_critics}")
        if n_quantiles is not None and (isinstance(n_quantiles, bool) or not isinstance(n_quantiles, int) or n_quantiles < 1):
            raise ValueError(f"n_quantiles must be None (one Q-value per network) or an integer >= 1, got {n_quantiles!r}")
        self.n_quantiles = n_quantiles
        self.n_critics = n_critics
        self.critic_activation_fn = critic_activation_fn
        self.critic_layer_norm = critic_layer_norm
        kwargs.setdefault("share_features_extractor", False)
        if isinstance(net_arch, dict):
            self.qf_arch = list(net_arch.get("qf", DEFAULT_QF_ARCH))
        elif isinstance(net_arch, list) and not (net_arch and isinstance(net_arch[0], dict)):
            self.qf_arch = list(net_arch)
        else:
            self.qf_arch = list(DEFAULT_QF_ARCH)
        super().__init__(observation_space, action_space, lr_schedule, net_arch, activation_fn, *args, **kwargs)

    def _build(self, lr_schedule: Schedule) -> None:
        # PPO's actor + value head and its optimizer (over these parameters only).
        super()._build(lr_schedule)
        # Paper step 1: Q-critic phi with its own features extractor, and targets theta_targ <- theta, phi_targ <- phi.
        self.critic = self.make_critic()
        self.critic_target = self.make_critic()
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.set_training_mode(False)
        self.actor_target = copy.deepcopy(self._online_deterministic_actor())
        self.actor_target.requires_grad_(False)
        # Learning rates are set by the algorithm from its own schedules before every update.
        self.critic.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
        self.actor_optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.deterministic_actor_parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    @property
    def distributional(self) -> bool:
        """Whether the critic outputs quantiles (``n_quantiles``), as TQC's, rather than one Q-value per network."""
        return self.n_quantiles is not None

    def make_critic(self) -> ContinuousCritic | QuantileCritic:
        """
        Build a Q-critic with its own features extractor (as TD3 does by default): SB3's ``ContinuousCritic``,
        or sb3-contrib's TQC ``Critic`` when ``n_quantiles`` is set.
        """
        features_extractor = self.make_features_extractor()
        critic_kwargs = dict(
            net_arch=self.qf_arch,
            features_extractor=features_extractor,
            features_dim=features_extractor.features_dim,
            activation_fn=self.critic_activation_fn,
            normalize_images=self.normalize_images,
            n_critics=self.n_critics,
            share_features_extractor=False,
        )
        critic: ContinuousCritic | QuantileCritic
        if self.n_quantiles is None:
            critic = ContinuousCritic(self.observation_space, self.action_space, **critic_kwargs)  # type: ignore[arg-type]
        else:
            critic = QuantileCritic(self.observation_space, self.action_space, n_quantiles=self.n_quantiles, **critic_kwargs)  # type: ignore[arg-type]
        if self.critic_layer_norm:
            # The same Q-networks, each hidden layer followed by a LayerNorm (under the same names, qf0, qf1...).
            input_dim = features_extractor.features_dim + get_action_dim(self.action_space)
            for index in range(self.n_critics):
                layers = create_mlp(
                    input_dim,
                    self.n_quantiles or 1,
                    self.qf_arch,
                    self.critic_activation_fn,
                    post_linear_modules=[nn.LayerNorm],
                )
                critic.q_networks[index] = nn.Sequential(*layers)
                critic.add_module(f"qf{index}", critic.q_networks[index])
        return critic.to(self.device)

    def _online_deterministic_actor(self) -> DeterministicActor:
        # A view over the online modules (not registered, so no parameter is stored twice).
        if isinstance(self.mlp_extractor, MlpExtractor):
            latent_pi: nn.Module = self.mlp_extractor.policy_net
        else:
            latent_pi = ActorLatent(self.mlp_extractor)
        return DeterministicActor(self.pi_features_extractor, latent_pi, self.action_net, self.normalize_images)

    def deterministic_actor_parameters(self) -> list[nn.Parameter]:
        """Parameters of mu_theta(s) (the actor's mean, without ``log_std``), in the target actor's order."""
        return list(self._online_deterministic_actor().parameters())

    def _mean_to_critic_scale(self, mean: th.Tensor) -> th.Tensor:
        if self.squash_output:
            # gSDE with squashing: the mode is tanh(mean), already in [-1, 1].
            return th.tanh(mean)
        low = th.as_tensor(self.action_space.low, device=mean.device, dtype=mean.dtype)  # type: ignore[attr-defined]
        high = th.as_tensor(self.action_space.high, device=mean.device, dtype=mean.dtype)  # type: ignore[attr-defined]
        return 2.0 * (mean - low) / (high - low) - 1.0

    def critic_action(self, obs: PyTorchObs, mu_bound: str = "clip") -> th.Tensor:
        """
        mu_theta(s) of the online actor (the same network PPO trains), in the critic's action scale
        ([-1, 1] are the bounds), bounded by ``mu_bound``. Differentiable w.r.t. the actor.
        """
        return self.critic_action_and_mean(obs, mu_bound)[0]

    def critic_action_and_mean(self, obs: PyTorchObs, mu_bound: str = "clip") -> tuple[th.Tensor, th.Tensor]:
        """``critic_action(obs)`` and the Gaussian's mean it comes from (in the actor's own units), from one pass."""
        mean = self._online_deterministic_actor()(obs)
        if self.squash_output:
            return self._mean_to_critic_scale(mean), mean
        return bound_action(self._mean_to_critic_scale(mean), mu_bound), mean

    def target_critic_action(self, obs: PyTorchObs) -> th.Tensor:
        """mu_theta_targ(s') in the critic's action scale, clamped to the bounds (no gradient)."""
        with th.no_grad():
            return self._mean_to_critic_scale(self.actor_target(obs)).clamp(-1.0, 1.0)

    def set_training_mode(self, mode: bool) -> None:
        super().set_training_mode(mode)
        # Targets stay in eval mode (matters for batch norm / dropout only), as in SB3's TD3.
        self.critic_target.set_training_mode(False)
        self.actor_target.train(False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dict(
                n_critics=self.n_critics,
                critic_activation_fn=self.critic_activation_fn,
                critic_layer_norm=self.critic_layer_norm,
                n_quantiles=self.n_quantiles,
            )
        )
        return data


MlpPolicy = HMFPPolicy


class CnnPolicy(HMFPPolicy):
    """HMFP policy for image observations (``NatureCNN`` features). Same arguments as ``HMFPPolicy``."""

    def __init__(self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = NatureCNN, **kwargs: Any):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


class MultiInputPolicy(HMFPPolicy):
    """HMFP policy for ``Dict`` observations (``CombinedExtractor``). Same arguments as ``HMFPPolicy``."""

    def __init__(self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = CombinedExtractor, **kwargs: Any):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


def hmfp_policy_class(policy_class: type[ActorCriticPolicy]) -> type[HMFPPolicy]:
    """
    The HMFP policy for an ``ActorCriticPolicy`` subclass: the class itself if it is an ``HMFPPolicy``, otherwise
    a class combining HMFP's critic part with it (``HMFPPolicy`` first in the MRO), so that a PPO user's own
    policy (custom ``mlp_extractor``, features extractor, heads) trains with HMFP and the same ``policy_kwargs``.

    :raises TypeError: for a class that is no ``ActorCriticPolicy`` (HMFP's actor is PPO's Gaussian policy)
    """
    if not (isinstance(policy_class, type) and issubclass(policy_class, ActorCriticPolicy)):
        raise TypeError(f"HMFP's policy must be an ActorCriticPolicy subclass (as PPO's), got {policy_class!r}")
    if issubclass(policy_class, HMFPPolicy):
        return policy_class
    same = {ActorCriticPolicy: MlpPolicy, ActorCriticCnnPolicy: CnnPolicy, MultiInputActorCriticPolicy: MultiInputPolicy}
    if policy_class in same:  # PPO's own MlpPolicy, CnnPolicy, MultiInputPolicy: HMFP's of the same name
        return same[policy_class]
    combined = _COMBINED.get(policy_class)
    if combined is None:
        combined = type(
            f"HMFP{policy_class.__name__}",
            (HMFPPolicy, policy_class),
            {"__module__": __name__, "__doc__": f"{policy_class.__name__} with HMFP's Q-critic and target networks."},
        )
        _COMBINED[policy_class] = combined
    return combined


#: The combined classes made so far, so that one user class always maps to the same HMFP class.
_COMBINED: dict[type[ActorCriticPolicy], type[HMFPPolicy]] = {}
