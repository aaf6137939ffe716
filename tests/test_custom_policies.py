"""A PPO user's own policies work with HMFP: SB3's custom-policy patterns, unmodified, through learn, save and load."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from models import SMALL, off_policy_phase
from stable_baselines3.common.envs import FakeImageEnv
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_hmfp import HMFP
from sb3_hmfp.hmfp.policies import HMFPPolicy, hmfp_policy_class


# SB3's documentation, "Advanced Example" of custom policies (custom actor and value networks), as written there.
class CustomNetwork(nn.Module):
    def __init__(self, feature_dim: int, last_layer_dim_pi: int = 64, last_layer_dim_vf: int = 64):
        super().__init__()
        self.latent_dim_pi = last_layer_dim_pi
        self.latent_dim_vf = last_layer_dim_vf
        self.policy_net = nn.Sequential(nn.Linear(feature_dim, last_layer_dim_pi), nn.ReLU())
        self.value_net = nn.Sequential(nn.Linear(feature_dim, last_layer_dim_vf), nn.ReLU())

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.policy_net(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return self.value_net(features)


class CustomActorCriticPolicy(ActorCriticPolicy):
    def __init__(self, observation_space, action_space, lr_schedule, *args, **kwargs):
        kwargs["ortho_init"] = False
        super().__init__(observation_space, action_space, lr_schedule, *args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = CustomNetwork(self.features_dim)


class OwnActorLatent(nn.Module):
    """An extractor with no ``policy_net`` attribute: only ``forward_actor`` says what the actor computes."""

    def __init__(self, feature_dim: int):
        super().__init__()
        self.latent_dim_pi = self.latent_dim_vf = 16
        self.shared = nn.Linear(feature_dim, 16)
        self.value_layer = nn.Linear(16, 16)

    def forward(self, features):
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features):
        return th.tanh(self.shared(features))

    def forward_critic(self, features):
        return th.relu(self.value_layer(th.tanh(self.shared(features))))


class OwnLatentPolicy(ActorCriticPolicy):
    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = OwnActorLatent(self.features_dim)


# SB3's documentation, custom features extractor.
class CustomExtractor(BaseFeaturesExtractor):
    def __init__(self, observation_space: gym.spaces.Box, features_dim: int = 32):
        super().__init__(observation_space, features_dim)
        self.net = nn.Sequential(nn.Linear(int(np.prod(observation_space.shape)), features_dim), nn.ReLU())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


def round_trip(model: HMFP, path) -> HMFP:
    """Train, save, load: the loaded model predicts exactly what the trained one did, and trains on."""
    model.learn(256)
    observations = np.stack([model.observation_space.sample() for _ in range(5)])
    expected, _ = model.predict(observations, deterministic=True)
    model.save(path)
    loaded = HMFP.load(path, env=model.get_env())
    np.testing.assert_allclose(loaded.predict(observations, deterministic=True)[0], expected, rtol=1e-6)
    loaded.learn(128, reset_num_timesteps=False)
    return loaded


@pytest.mark.parametrize(
    "policy, policy_kwargs",
    [
        (CustomActorCriticPolicy, {}),
        (OwnLatentPolicy, {}),
        ("MlpPolicy", dict(features_extractor_class=CustomExtractor, features_extractor_kwargs=dict(features_dim=16))),
        ("MlpPolicy", dict(net_arch=[])),
        (ActorCriticPolicy, dict(net_arch=dict(pi=[32], vf=[32]))),
    ],
    ids=[
        "custom mlp_extractor",
        "extractor without policy_net",
        "custom features extractor",
        "net_arch=[]",
        "plain ActorCriticPolicy",
    ],
)
def test_sb3_custom_policy_patterns_learn_save_and_load(policy, policy_kwargs, tmp_path):
    model = HMFP(policy, "Pendulum-v1", policy_kwargs=policy_kwargs, seed=0, **SMALL)
    assert isinstance(model.policy, HMFPPolicy)
    if isinstance(policy, type):
        assert isinstance(model.policy, policy)  # the user's class, with HMFP's critic part beside it
    loaded = round_trip(model, tmp_path / "model.zip")
    assert loaded._n_critic_updates > model._n_critic_updates > 0


def test_the_dpg_step_moves_the_users_actor_but_not_its_value_branch():
    model = HMFP(OwnLatentPolicy, "Pendulum-v1", seed=0, **dict(SMALL, n_epochs=1))
    model.learn(128)  # fills the buffer past learning_starts
    actor = [p.detach().clone() for p in model.policy.mlp_extractor.shared.parameters()]
    value = [p.detach().clone() for p in model.policy.mlp_extractor.value_layer.parameters()]
    off_policy_phase(model)
    assert any(not th.equal(a, p) for a, p in zip(actor, model.policy.mlp_extractor.shared.parameters()))
    assert all(th.equal(v, p) for v, p in zip(value, model.policy.mlp_extractor.value_layer.parameters()))


def test_one_user_class_maps_to_one_hmfp_class_and_non_policies_are_refused():
    assert hmfp_policy_class(CustomActorCriticPolicy) is hmfp_policy_class(CustomActorCriticPolicy)
    assert hmfp_policy_class(HMFPPolicy) is HMFPPolicy
    with pytest.raises(TypeError, match="must be an ActorCriticPolicy subclass"):
        HMFP(nn.Linear, "Pendulum-v1")


def image_env() -> gym.Env:
    return FakeImageEnv(action_dim=2, screen_height=36, screen_width=36, n_channels=1, discrete=False)


@pytest.mark.parametrize("share", [False, True])
def test_cnn_policy_value_features_move_only_when_shared_on_purpose(share):
    kwargs = {} if not share else dict(policy_kwargs=dict(share_features_extractor=True))
    model = HMFP("CnnPolicy", image_env(), seed=0, **dict(SMALL, n_epochs=1), **kwargs)
    assert model.policy.share_features_extractor is share  # separate extractors unless asked
    model.learn(128)
    value_features = [p.detach().clone() for p in model.policy.vf_features_extractor.parameters()]
    off_policy_phase(model)
    moved = any(not th.equal(v, p) for v, p in zip(value_features, model.policy.vf_features_extractor.parameters()))
    assert moved is share
