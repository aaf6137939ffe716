"""HMFP: one actor trained by PPO's clipped surrogate and by DDPG's deterministic policy gradient."""

import copy
import io
import json
import pathlib
import threading
from collections.abc import Iterable
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import DictReplayBuffer, NStepReplayBuffer, ReplayBuffer, RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, get_parameters_by_name, polyak_update, update_learning_rate
from stable_baselines3.her.her_replay_buffer import HerReplayBuffer
from torch.nn import functional as F

from sb3_hmfp.checkpoints import check_model_zip
from sb3_hmfp.hmfp.policies import MU_BOUNDS, CnnPolicy, HMFPPolicy, MlpPolicy, MultiInputPolicy, hmfp_policy_class

SelfHMFP = TypeVar("SelfHMFP", bound="HMFP")


class ReplayBufferFeeder(BaseCallback):
    """
    Paper step 4: puts every transition that PPO collects into the replay buffer too.

    It runs first at every environment step of ``collect_rollouts``, where the locals still hold the
    environment's raw reward (PPO adds its timeout bootstrap only afterwards) and the action that was
    actually applied (``clipped_actions``). Storage is SB3's own ``OffPolicyAlgorithm._store_transition``:
    terminal observation as s' when an episode ends, truncation kept apart from termination
    (``TimeLimit.truncated`` -> the buffer's ``timeouts``), unnormalised observations and rewards
    under ``VecNormalize``, the action rescaled to [-1, 1].
    """

    model: "HMFP"

    def _on_step(self) -> bool:
        self.model._store_rollout_transition(
            self.locals["clipped_actions"],
            self.locals["new_obs"],
            self.locals["rewards"],
            self.locals["dones"],
            self.locals["infos"],
        )
        return True


#: The range the adaptive trust region keeps its coefficient in (so that it neither vanishes nor overflows).
KL_COEF_BOUNDS = (1e-8, 1e8)


class HMFP(PPO):
    """
    Hybrid Model-Free Policy (HMFP): PPO and DDPG training one actor.

    Paper: "Environment Interaction of a Bipedal Robot using Model-Free Control Framework Hybrid
    off-Policy and on-Policy Reinforcement Learning Algorithm". Every rollout collected by the
    stochastic Gaussian policy is used twice: for PPO's clipped-surrogate epochs (steps 5-6), and,
    through a replay buffer, for ``n_off_policy_updates`` DDPG updates (steps 7-12) in which a Q-critic
    is regressed to r + gamma (1 - d) Q_targ(s', mu_targ(s')) and the *same* actor's mean mu_theta(s)
    ascends Q(s, mu_theta(s)). TD3's twin critics, target smoothing and delayed actor updates are options.

    :param policy: The policy model to use (MlpPolicy, CnnPolicy, MultiInputPolicy), or any SB3
        ``ActorCriticPolicy`` subclass (a PPO policy of one's own), which gets HMFP's Q-critic and targets beside it
    :param env: The environment to learn from (if registered in Gym, can be str); needs a ``Box`` action space
    :param learning_rate: PPO's learning rate (actor and value head), a float or a schedule of the
        remaining progress (1 -> 0). The paper's actor learning rate.
    :param n_steps: Number of steps to run for each environment per rollout (per update)
    :param batch_size: PPO minibatch size
    :param n_epochs: Number of PPO epochs per rollout
    :param gamma: Discount factor (PPO's GAE and, unless ``off_policy_gamma`` is given, the Q target)
    :param gae_lambda: GAE bias/variance trade-off
    :param clip_range: PPO clipping parameter epsilon, a float or a schedule
    :param clip_range_vf: Clipping of the value function (None: no clipping), a float or a schedule
    :param normalize_advantage: Whether to normalise PPO's advantages
    :param ent_coef: Entropy coefficient of the PPO loss
    :param vf_coef: Value-function coefficient of the PPO loss
    :param max_grad_norm: Maximum gradient norm of the PPO step
    :param use_sde: Whether to use generalised State Dependent Exploration (gSDE)
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at rollout start)
    :param rollout_buffer_class: Rollout buffer class (None: chosen from the observation space)
    :param rollout_buffer_kwargs: Keyword arguments for the rollout buffer
    :param target_kl: Stop PPO's epochs early when the approximate KL exceeds this (None: no limit)
    :param critic_learning_rate: Learning rate of the Q-critic(s), a float or a schedule (paper: 2e-3)
    :param actor_learning_rate: Learning rate of the off-policy actor step (its own Adam), a float or a
        schedule; None uses ``learning_rate``
    :param buffer_size: Replay buffer capacity, in transitions
    :param learning_starts: Off-policy updates start once the replay buffer holds this many transitions
    :param off_policy_batch_size: Minibatch size of each off-policy update
    :param tau: Polyak coefficient of the target networks (targ <- (1 - tau) targ + tau online)
    :param off_policy_gamma: Discount factor of the Q target, r + off_policy_gamma (1 - d) Q_targ(s', mu_targ(s')),
        where rl-zoo's tuned off-policy walker entries (SAC, TQC, TD3) discount by 0.98 while its PPO entry
        discounts by 0.999: a shorter horizon bootstraps less error into the critic that steers the actor. None
        (default): ``gamma``, one discount for both halves, as in the paper. An n-step replay buffer discounts
        by it too
    :param off_policy_n_steps: Steps of reward in the Q target (SB3's n-step returns, its ``NStepReplayBuffer``):
        y = r_t + ... + g^(k-1) r_(t+k-1) + g^k (1 - d) Q_targ(s_(t+k), mu_targ(s_(t+k))) with g the Q target's
        discount and k = n, or fewer where the episode ends; SB3's off-policy algorithms call it ``n_steps``,
        which is PPO's rollout length here. 1 (default): the one-step target. Only with the default
        ``replay_buffer_class`` (None) and Box observations, as in SB3
    :param n_off_policy_updates: Number of off-policy (DDPG) updates after each PPO update; 0 is plain PPO
    :param off_policy_actor_weight: Weight of the off-policy actor loss -Q(s, mu_theta(s)); 0 trains the
        critic but leaves the actor to PPO
    :param critic_warmup_updates: The off-policy actor step starts only after this many critic updates, so that a
        critic still fitting its first targets does not steer the actor (the critic and its target train from
        ``learning_starts`` on); 0 (default): from the first update. ``from_ppo`` sets it, because a trained PPO
        actor would otherwise be moved by a newborn critic
    :param off_policy_kl_coef: Weight of a trust region on the off-policy actor step: the loss gains
        ``off_policy_kl_coef * KL(pi_ref(.|s) || pi_theta(.|s))`` over the replay batch, where ``pi_ref`` is the policy
        as the off-policy phase began (just after PPO's epochs) and both Gaussians have the current ``log_std``, so
        the KL is ``sum((mu_theta(s) - mu_ref(s))^2 / (2 sigma^2))``. It keeps the DPG steps from carrying the actor
        far from the policy that PPO's clipped update left; 0 (default): no trust region. Needs a state-independent
        ``log_std`` (not gSDE)
    :param off_policy_target_kl: With ``off_policy_kl_coef > 0``, adapt the coefficient after each off-policy phase
        toward this mean KL, as PPO's adaptive KL penalty does: doubled when the phase's mean KL exceeded 1.5 times
        the target, halved when it stayed under the target / 1.5, within [1e-8, 1e8] (``off_policy_kl_coef`` is then
        the start value; PPO's own clipped epochs typically move the policy by an approximate KL of 0.01-0.02).
        None (default): a fixed coefficient
    :param mu_bound: How mu_theta(s) is kept inside the action bounds for the Q-gradient: ``"clip"``
        (clamp; the gradient passes except where it would push an out-of-bounds mean further out),
        ``"tanh"`` (squash; an ablation only: Q is then asked about tanh(mu) while the env executes and the
        target evaluates clip(mu), so the actor is pushed further out than Q's best action) or ``"none"``
    :param n_critics: Number of Q-networks (1: DDPG; 2: TD3's clipped double-Q). None: ``policy_kwargs``'
        ``n_critics`` where it is given (where SB3's TD3 and sb3-contrib's TQC take it), else 1
    :param top_quantiles_to_drop_per_net: With a distributional critic (``policy_kwargs=dict(n_quantiles=...)``,
        TQC's critic): the Q target pools the target critic's quantiles at (s', mu_targ(s')) over every network,
        sorts them and drops the highest ``top_quantiles_to_drop_per_net * n_critics``, which controls
        overestimation in place of TD3's minimum over the networks (TQC, Kuznetsov et al. 2020; sb3-contrib's
        ``TQC.train``). Default 2, TQC's. Unused with the scalar critic
    :param policy_delay: The actor and the targets are updated once every ``policy_delay`` critic updates
    :param target_policy_noise: Std of the Gaussian noise added to the target action (TD3 smoothing),
        in the [-1, 1] action scale; 0 is DDPG
    :param target_noise_clip: Limit of the absolute value of the target policy noise
    :param off_policy_max_grad_norm: Gradient-norm clipping of the off-policy critic and actor steps
        (None: no clipping, as DDPG)
    :param averaged_policy_tau: Polyak coefficient of an average of the policy's weights that ``predict`` acts
        with (so evaluations, ``EvalCallback``'s best model and a saved agent's use): after each rollout's updates,
        ``averaged <- (1 - tau) averaged + tau policy`` over every weight (the first update copies the policy;
        batch-norm statistics are copied). Rollouts are still collected, and every update made, by the policy
        itself, which stays ``model.policy``; the average is ``model.averaged_policy``. Averaging the weights
        along training (stochastic weight averaging in RL, Nikishin et al. 2018) takes out the rollout-to-rollout
        noise of the updates, by which a good policy scores well at one rollout and falls at the next. 0.1
        averages over ~10 rollouts. None (default): no average, ``predict`` acts with the policy
    :param replay_buffer_class: Replay buffer class (None: ``ReplayBuffer``, ``DictReplayBuffer`` for Dict
        observations)
    :param replay_buffer_kwargs: Keyword arguments for the replay buffer
    :param stats_window_size: Window size for the rollout logging (number of episodes to average)
    :param tensorboard_log: The log location for tensorboard (None: no logging)
    :param policy_kwargs: Additional arguments for the policy on creation, e.g.
        ``net_arch=dict(pi=[64, 64], vf=[64, 64], qf=[400, 300])``
    :param verbose: 0 no output, 1 info messages (such as device or wrappers used), 2 debug messages
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run ("auto": GPU if possible)
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }
    policy: HMFPPolicy
    replay_buffer: ReplayBuffer
    #: The average of the policy's weights that ``predict`` acts with (``averaged_policy_tau``), else None.
    averaged_policy: HMFPPolicy | None = None

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        n_steps: int = 2048,
        batch_size: int = 64,
        n_epochs: int = 10,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        clip_range_vf: None | float | Schedule = None,
        normalize_advantage: bool = True,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        max_grad_norm: float = 0.5,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        target_kl: float | None = None,
        critic_learning_rate: float | Schedule = 2e-3,
        actor_learning_rate: float | Schedule | None = None,
        buffer_size: int = 1_000_000,
        learning_starts: int = 1000,
        off_policy_batch_size: int = 64,
        tau: float = 0.005,
        off_policy_gamma: float | None = None,
        off_policy_n_steps: int = 1,
        n_off_policy_updates: int = 64,
        off_policy_actor_weight: float = 1.0,
        critic_warmup_updates: int = 0,
        off_policy_kl_coef: float = 0.0,
        off_policy_target_kl: float | None = None,
        mu_bound: str = "clip",
        n_critics: int | None = None,
        top_quantiles_to_drop_per_net: int = 2,
        policy_delay: int = 1,
        target_policy_noise: float = 0.0,
        target_noise_clip: float = 0.5,
        off_policy_max_grad_norm: float | None = None,
        averaged_policy_tau: float | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        if n_critics is None:
            n_critics = (policy_kwargs or {}).get("n_critics", 1)
        _check_hyperparameters(locals())
        if not isinstance(policy, str):
            policy = hmfp_policy_class(policy)  # a PPO user's own ActorCriticPolicy gets HMFP's critic part
        policy_kwargs = dict(policy_kwargs or {})
        if policy_kwargs.setdefault("n_critics", n_critics) != n_critics:
            raise ValueError(
                f"n_critics is given twice with different values: n_critics={n_critics}, "
                f"policy_kwargs['n_critics']={policy_kwargs['n_critics']}"
            )
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            batch_size=batch_size,
            n_epochs=n_epochs,
            gamma=gamma,
            gae_lambda=gae_lambda,
            clip_range=clip_range,
            clip_range_vf=clip_range_vf,
            normalize_advantage=normalize_advantage,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            rollout_buffer_class=rollout_buffer_class,
            rollout_buffer_kwargs=rollout_buffer_kwargs,
            target_kl=target_kl,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            device=device,
            seed=seed,
            _init_setup_model=False,
        )
        if self.env is not None and not isinstance(self.action_space, spaces.Box):
            raise ValueError(
                f"HMFP needs a continuous Box action space (its Q-critic and deterministic actor work on "
                f"real-valued actions), but the environment's action space is {self.action_space}"
            )
        if replay_buffer_class is not None and issubclass(replay_buffer_class, HerReplayBuffer):
            raise ValueError(
                "HMFP does not support HerReplayBuffer: its goal relabelling changes rewards that PPO's half of the "
                "update never sees; use ReplayBuffer, DictReplayBuffer or NStepReplayBuffer"
            )
        if off_policy_kl_coef > 0 and use_sde:
            raise ValueError(
                "off_policy_kl_coef needs a state-independent log_std; with use_sde=True the Gaussian's std depends "
                "on the state: set off_policy_kl_coef=0 or use_sde=False"
            )
        if off_policy_target_kl is not None and not off_policy_kl_coef > 0:
            raise ValueError(
                "off_policy_target_kl adapts the trust region's coefficient: give off_policy_kl_coef > 0 as its start value"
            )
        if self.env is not None and n_off_policy_updates > 0:
            # SB3's buffers hold ``buffer_size // n_envs`` steps of each env: fewer transitions than buffer_size.
            capacity = (buffer_size // self.n_envs) * self.n_envs
            needed = max(learning_starts, off_policy_batch_size)
            if needed > capacity:
                raise ValueError(
                    f"HMFP: the off-policy updates would never run: they wait for max(learning_starts={learning_starts}, "
                    f"off_policy_batch_size={off_policy_batch_size}) = {needed} transitions, but the replay buffer holds "
                    f"at most {capacity} (buffer_size={buffer_size} over n_envs={self.n_envs} envs)"
                )
        self.critic_learning_rate = critic_learning_rate
        self.actor_learning_rate = actor_learning_rate
        self.buffer_size = buffer_size
        self.learning_starts = learning_starts
        self.off_policy_batch_size = off_policy_batch_size
        self.tau = tau
        self.off_policy_gamma = off_policy_gamma
        self.off_policy_n_steps = off_policy_n_steps
        self.n_off_policy_updates = n_off_policy_updates
        self.off_policy_actor_weight = off_policy_actor_weight
        self.critic_warmup_updates = critic_warmup_updates
        self.off_policy_kl_coef = off_policy_kl_coef
        self.off_policy_target_kl = off_policy_target_kl
        self.mu_bound = mu_bound
        self.n_critics = n_critics
        self.top_quantiles_to_drop_per_net = top_quantiles_to_drop_per_net
        self.policy_delay = policy_delay
        self.target_policy_noise = target_policy_noise
        self.target_noise_clip = target_noise_clip
        self.off_policy_max_grad_norm = off_policy_max_grad_norm
        self.averaged_policy_tau = averaged_policy_tau
        self.replay_buffer_class = replay_buffer_class
        self.replay_buffer_kwargs = replay_buffer_kwargs or {}
        # Total number of off-policy (critic) updates done so far: drives ``policy_delay``.
        self._n_off_policy_updates = 0
        # Number of updates of the averaged policy so far (0: predict acts with the policy itself).
        self._n_averaged_policy_updates = 0

        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self.critic_lr_schedule = FloatSchedule(self.critic_learning_rate)
        self.actor_lr_schedule = FloatSchedule(
            self.learning_rate if self.actor_learning_rate is None else self.actor_learning_rate
        )
        if self.off_policy_n_steps > 1 and isinstance(self.observation_space, spaces.Dict):
            raise ValueError(
                f"HMFP: off_policy_n_steps={self.off_policy_n_steps} needs Box observations: SB3's NStepReplayBuffer "
                "has no Dict version (set off_policy_n_steps=1)"
            )
        # Resolved here, not stored: ``load(path, off_policy_n_steps=...)`` sets up the model again, and a class
        # stored at the first set-up would keep the saved buffer's kind (a 1-step target for a 3-step one, say).
        replay_buffer_class = self.replay_buffer_class
        replay_buffer_kwargs = {"handle_timeout_termination": True, **self.replay_buffer_kwargs}
        if replay_buffer_class is None:
            if self.off_policy_n_steps > 1:
                replay_buffer_class = NStepReplayBuffer
                replay_buffer_kwargs["n_steps"] = self.off_policy_n_steps
            elif isinstance(self.observation_space, spaces.Dict):
                replay_buffer_class = DictReplayBuffer
            else:
                replay_buffer_class = ReplayBuffer
        if issubclass(replay_buffer_class, NStepReplayBuffer):
            replay_buffer_kwargs.setdefault("gamma", self.q_gamma)  # its discounts enter the Q target
        self.replay_buffer = replay_buffer_class(
            self.buffer_size,
            self.observation_space,  # type: ignore[arg-type]
            self.action_space,
            device=self.device,
            n_envs=self.n_envs,
            **replay_buffer_kwargs,
        )
        if self.policy.distributional and self.top_quantiles_to_drop_per_net >= self.policy.n_quantiles:
            raise ValueError(
                f"HMFP: top_quantiles_to_drop_per_net={self.top_quantiles_to_drop_per_net} would drop every one of "
                f"each network's n_quantiles={self.policy.n_quantiles} quantiles from the Q target: give fewer"
            )
        # Batch-norm running statistics (online, target) that every target update copies, found once as
        # SB3's TD3 does (empty for networks without batch norm); ``load`` fills these tensors in place.
        online_actor = self.policy._online_deterministic_actor()
        self._batch_norm_stats = [
            (get_parameters_by_name(online, ["running_"]), get_parameters_by_name(target, ["running_"]))
            for online, target in ((self.policy.critic, self.policy.critic_target), (online_actor, self.policy.actor_target))
        ]
        self.averaged_policy = None
        if self.averaged_policy_tau is not None:
            self.averaged_policy = copy.deepcopy(self.policy).requires_grad_(False)
            self.averaged_policy.set_training_mode(False)

    # ------------------------------------------------------------------ rollouts (paper steps 3-4)

    def _init_callback(self, callback: MaybeCallback, progress_bar: bool = False) -> BaseCallback:
        # The replay feeder comes first, so that every transition is stored even when a user's
        # callback stops training at that step.
        if isinstance(callback, list):
            callback = CallbackList(callback)
        if callback is not None and not isinstance(callback, BaseCallback):
            callback = ConvertCallback(callback)
        callbacks: list[BaseCallback] = [ReplayBufferFeeder()] + ([callback] if callback is not None else [])
        return super()._init_callback(CallbackList(callbacks), progress_bar)

    def _store_rollout_transition(
        self,
        applied_actions: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        rewards: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """
        Store one vectorised step of the rollout in the replay buffer.

        :param applied_actions: the actions the environment received (clipped to its bounds)
        :param new_obs: observations returned by ``env.step`` (reset observations where ``dones``)
        :param rewards: the environment's rewards, before PPO's timeout bootstrap
        :param dones: episode ends (termination or truncation)
        :param infos: the step's infos (terminal observations, ``TimeLimit.truncated``)
        """
        buffer_actions = self.policy.scale_action(applied_actions)
        # ``_store_transition`` advances ``_last_obs`` as the off-policy loop expects; the rollout
        # loop still needs its own ``_last_obs`` and advances it itself. The replay side keeps its own
        # copy: when a callback stops ``collect_rollouts`` early, PPO's ``_last_obs`` is left one step
        # behind the env, and the next ``learn(reset_num_timesteps=False)`` would store a transition
        # whose s is not the previous s'.
        rollout_last_obs = self._last_obs
        if getattr(self, "_replay_last_obs", None) is not None:
            self._last_obs = self._replay_last_obs
        OffPolicyAlgorithm._store_transition(self, self.replay_buffer, buffer_actions, new_obs, rewards, dones, infos)  # type: ignore[arg-type]
        self._replay_last_obs = self._last_obs
        self._last_obs = rollout_last_obs

    save_replay_buffer = OffPolicyAlgorithm.save_replay_buffer

    def load_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        """
        Load a replay buffer saved with ``save_replay_buffer`` (SB3's ``OffPolicyAlgorithm.load_replay_buffer``),
        refusing one made for other observation or action spaces or another number of envs, which would load
        and then fail in ``learn`` (or, worse, train on transitions of another task), and one whose Q target
        differs from the model's (another ``off_policy_n_steps`` or n-step discount), which would replace the
        model's target without a word.

        :param path: the pickled replay buffer
        :param truncate_last_traj: passed on to SB3 (only used by ``HerReplayBuffer``, which HMFP refuses)
        """
        previous = self.replay_buffer
        OffPolicyAlgorithm.load_replay_buffer(self, path, truncate_last_traj)  # type: ignore[arg-type]
        loaded = self.replay_buffer
        problems = []

        def one_line(space: spaces.Space) -> str:
            return " ".join(repr(space).split())

        if loaded.observation_space != self.observation_space:
            problems.append(
                f"observation space {one_line(loaded.observation_space)} (the model's: {one_line(self.observation_space)})"
            )
        if loaded.action_space != self.action_space:
            problems.append(f"action space {one_line(loaded.action_space)} (the model's: {one_line(self.action_space)})")
        if self.env is not None and loaded.n_envs != self.n_envs:
            problems.append(f"n_envs={loaded.n_envs} (the model's env has {self.n_envs})")
        loaded_target, model_target = _q_target_of(loaded), _q_target_of(previous)
        if loaded_target != model_target:
            problems.append(f"{loaded_target} (the model's: {model_target})")
        if problems:
            self.replay_buffer = previous
            raise ValueError(f"{path} is a replay buffer for another setting: {'; '.join(problems)}")

    # ------------------------------------------------------------------ updates (paper steps 5-12)

    def train(self) -> None:
        """
        One HMFP update: PPO's clipped-surrogate epochs on the rollout, then the off-policy updates, then (with
        ``averaged_policy_tau``) the averaged policy's step toward the updated policy.
        """
        self._train_on_policy()
        self._train_off_policy()
        self._update_averaged_policy()

    def _update_averaged_policy(self) -> None:
        if self.averaged_policy is None or self.averaged_policy_tau is None:
            return
        # The first step copies: the average starts from a trained policy (also one loaded by from_ppo).
        tau = 1.0 if self._n_averaged_policy_updates == 0 else self.averaged_policy_tau
        polyak_update_foreach(self.policy.parameters(), self.averaged_policy.parameters(), tau)
        with th.no_grad():
            for online, averaged in zip(self.policy.buffers(), self.averaged_policy.buffers(), strict=True):
                averaged.copy_(online)
        self._n_averaged_policy_updates += 1

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """
        The action for an observation, as SB3's ``predict``: from the averaged policy once it has been updated
        (``averaged_policy_tau``), otherwise from the policy.
        """
        if self.averaged_policy is not None and self._n_averaged_policy_updates > 0:
            return self.averaged_policy.predict(observation, state, episode_start, deterministic)
        return super().predict(observation, state, episode_start, deterministic)

    def _train_on_policy(self) -> None:
        # Steps 5-6: advantages are computed by the rollout buffer; SB3's PPO update, unchanged.
        super().train()

    def _train_off_policy(self) -> None:
        # Steps 7-12: n DDPG (optionally TD3) updates on replay batches.
        stored = self.replay_buffer.size() * self.replay_buffer.n_envs
        self.logger.record("train/replay_buffer_size", stored)
        if self.n_off_policy_updates == 0 or stored < max(self.learning_starts, self.off_policy_batch_size):
            self.logger.record("train/n_off_policy_updates", self._n_off_policy_updates)
            return
        self.policy.set_training_mode(True)
        critic_lr = self.critic_lr_schedule(self._current_progress_remaining)
        actor_lr = self.actor_lr_schedule(self._current_progress_remaining)
        update_learning_rate(self.policy.critic.optimizer, critic_lr)
        update_learning_rate(self.policy.actor_optimizer, actor_lr)

        # The trust region's reference: the actor as PPO's epochs left it, frozen for this phase.
        reference = None
        if self.off_policy_kl_coef > 0 and self.off_policy_actor_weight > 0:
            reference = copy.deepcopy(self.policy._online_deterministic_actor()).requires_grad_(False)
        critic_losses, actor_losses, actor_qs, kls = [], [], [], []
        for _ in range(self.n_off_policy_updates):
            self._n_off_policy_updates += 1
            # Step 8: a batch from the replay buffer (normalised now if VecNormalize is used).
            batch = self.replay_buffer.sample(self.off_policy_batch_size, env=self._vec_normalize_env)
            critic_losses.append(self._update_critic(batch))
            if self._n_off_policy_updates % self.policy_delay == 0:
                # Weight 0: the critic learns, the actor is PPO's alone; so too during the critic's warm-up.
                if self.off_policy_actor_weight > 0 and self._n_off_policy_updates > self.critic_warmup_updates:
                    actor_loss, actor_q, kl = self._update_actor(batch.observations, reference)
                    actor_losses.append(actor_loss)
                    actor_qs.append(actor_q)
                    kls.append(kl)
                self._update_targets()

        # PPO's optimiser does not hold the critic, but PPO clips the gradient norm over every policy parameter:
        # gradients left here (the critic's regression, the actor's DPG step) would shrink PPO's next minibatch
        # steps. Clear them, as an update that owns its gradients should.
        self.policy.critic.optimizer.zero_grad(set_to_none=True)
        self.policy.actor_optimizer.zero_grad(set_to_none=True)
        self.logger.record("train/n_off_policy_updates", self._n_off_policy_updates)
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        self.logger.record("train/critic_learning_rate", critic_lr)
        self.logger.record("train/actor_learning_rate", actor_lr)
        if actor_losses:
            self.logger.record("train/off_policy_actor_loss", float(np.mean(actor_losses)))
            self.logger.record("train/actor_q", float(np.mean(actor_qs)))
            if reference is not None:
                kl = float(np.mean(kls))
                self.logger.record("train/off_policy_kl", kl)
                if self.off_policy_target_kl is not None:
                    if kl > 1.5 * self.off_policy_target_kl:
                        self.off_policy_kl_coef = min(self.off_policy_kl_coef * 2.0, KL_COEF_BOUNDS[1])
                    elif kl < self.off_policy_target_kl / 1.5:
                        self.off_policy_kl_coef = max(self.off_policy_kl_coef / 2.0, KL_COEF_BOUNDS[0])
                self.logger.record("train/off_policy_kl_coef", self.off_policy_kl_coef)

    @property
    def q_gamma(self) -> float:
        """The discount of the Q target: ``off_policy_gamma``, or ``gamma`` when that is None."""
        return self.gamma if self.off_policy_gamma is None else self.off_policy_gamma

    def _update_targets(self) -> None:
        # Step 12: Polyak averaging of both targets; batch-norm running statistics are copied, as SB3's TD3 does.
        online_actor = self.policy._online_deterministic_actor()
        polyak_update_foreach(self.policy.critic.parameters(), self.policy.critic_target.parameters(), self.tau)
        polyak_update_foreach(online_actor.parameters(), self.policy.actor_target.parameters(), self.tau)
        for online_stats, target_stats in self._batch_norm_stats:
            polyak_update(online_stats, target_stats, 1.0)

    def _update_critic(self, batch: Any) -> float:
        with th.no_grad():
            # Step 9: y = r + gamma (1 - d) Q_targ(s', mu_targ(s')); ``dones`` excludes time-limit truncations.
            next_actions = self.policy.target_critic_action(batch.next_observations)
            if self.target_policy_noise > 0:
                noise = (th.randn_like(next_actions) * self.target_policy_noise).clamp(
                    -self.target_noise_clip, self.target_noise_clip
                )
                next_actions = (next_actions + noise).clamp(-1.0, 1.0)
            if self.policy.distributional:
                # TQC: every network's quantiles pooled and sorted, the highest dropped (batch x kept quantiles).
                next_q = self.policy.critic_target(batch.next_observations, next_actions)
                n_kept = next_q.shape[1] * (next_q.shape[2] - self.top_quantiles_to_drop_per_net)
                next_q, _ = th.sort(next_q.reshape(next_q.shape[0], -1))
                next_q = next_q[:, :n_kept]
            else:
                next_q = th.cat(self.policy.critic_target(batch.next_observations, next_actions), dim=1)
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
            # An n-step buffer (SB3's NStepReplayBuffer) gives each sample's discount gamma^k, as TD3 reads it.
            discounts = getattr(batch, "discounts", None)
            target_q = batch.rewards + (1 - batch.dones) * (self.q_gamma if discounts is None else discounts) * next_q
        current_q = self.policy.critic(batch.observations, batch.actions)
        if self.policy.distributional:
            # Each network's quantiles regressed to all kept target quantiles (TQC.train's loss).
            critic_loss = quantile_huber_loss(current_q, target_q.unsqueeze(1))
        else:
            # Step 10: minimise (Q_phi(s, a) - y)^2 for every Q-network.
            critic_loss = sum(F.mse_loss(q, target_q) for q in current_q)
        assert isinstance(critic_loss, th.Tensor)
        self.policy.critic.optimizer.zero_grad()
        critic_loss.backward()
        if self.off_policy_max_grad_norm is not None:
            th.nn.utils.clip_grad_norm_(self.policy.critic.parameters(), self.off_policy_max_grad_norm)
        self.policy.critic.optimizer.step()
        return critic_loss.item()

    def _update_actor(self, observations: Any, reference: th.nn.Module | None = None) -> tuple[float, float, float]:
        # Step 11: ascend Q_phi(s, mu_theta(s)) with the actor PPO trains (mu_theta is its Gaussian mean).
        # Q_phi is only differentiated through here, not trained: its weights get no gradient (which would be
        # thrown away), sparing the backward pass Q1's weight-gradient products. The critic has its own
        # features extractor, so nothing of the actor is frozen; each flag is restored as it was.
        critic_flags = [(parameter, parameter.requires_grad) for parameter in self.policy.critic.parameters()]
        self.policy.critic.requires_grad_(False)
        try:
            action, mean = self.policy.critic_action_and_mean(observations, self.mu_bound)
            if self.policy.distributional:
                # TQC's actor objective: the mean of every network's quantiles.
                actor_q = self.policy.critic(observations, action).mean(dim=(1, 2)).unsqueeze(1)
            else:
                actor_q = self.policy.critic.q1_forward(observations, action)
            actor_loss = -self.off_policy_actor_weight * actor_q.mean()
            kl = th.zeros(())
            if reference is not None:
                # KL between Gaussians of one std: sum over actions of (mu - mu_ref)^2 / (2 sigma^2), batch mean.
                with th.no_grad():
                    reference_mean = reference(observations)
                    variance = th.exp(2 * self.policy.log_std)
                kl = (((mean - reference_mean) ** 2) / (2 * variance)).sum(dim=1).mean()
                actor_loss = actor_loss + self.off_policy_kl_coef * kl
            self.policy.actor_optimizer.zero_grad()
            actor_loss.backward()
        finally:
            for parameter, flag in critic_flags:
                parameter.requires_grad_(flag)
        if self.off_policy_max_grad_norm is not None:
            th.nn.utils.clip_grad_norm_(self.policy.deterministic_actor_parameters(), self.off_policy_max_grad_norm)
        self.policy.actor_optimizer.step()
        return actor_loss.item(), actor_q.mean().item(), kl.item()

    # ------------------------------------------------------------------ SB3 plumbing

    def learn(
        self: SelfHMFP,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "HMFP",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfHMFP:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        if reset_num_timesteps or self._last_obs is None:
            self._replay_last_obs = None  # the env is reset: the replay side starts from its first observation
            self._end_stored_episodes()
        return super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)

    def _end_stored_episodes(self) -> None:
        """
        Mark the replay buffer's newest transition of every env whose episode was still running as a time-limit
        truncation, before the env is reset (a ``learn`` that resets, a resumed run): an n-step target
        (``NStepReplayBuffer``) then stops there and bootstraps from its s', instead of adding the rewards of the
        next episode's first steps. A one-step target is unchanged (a truncation still bootstraps).
        """
        buffer = getattr(self, "replay_buffer", None)
        if buffer is None or (buffer.pos == 0 and not buffer.full):
            return
        last = (buffer.pos - 1) % buffer.buffer_size
        buffer.timeouts[last] = np.logical_or(buffer.timeouts[last], 1 - buffer.dones[last])

    def _excluded_save_params(self) -> list[str]:
        # The replay side's last observation belongs to the env of this process, like PPO's ``_last_obs``.
        return [
            *super()._excluded_save_params(),
            "critic_lr_schedule",
            "actor_lr_schedule",
            "_batch_norm_stats",
            "_replay_last_obs",
        ]

    def set_parameters(
        self,
        load_path_or_dict: str | pathlib.Path | io.BufferedIOBase | dict[str, dict],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """
        SB3's ``set_parameters``, where the average of the policy's weights follows this model's
        ``averaged_policy_tau``, not the file's: a model that averages, given parameters saved without an average
        (``HMFP.load(path, averaged_policy_tau=0.1)`` of a model trained without one), starts its average at its
        next update, as a new model does; a model that does not average leaves the file's average out.

        :param load_path_or_dict: a saved model (path or file-like) or a dictionary as ``get_parameters`` returns
        :param exact_match: whether every one of the model's parameter groups must be given (SB3's)
        :param device: where to load the file's tensors
        """
        if isinstance(load_path_or_dict, dict):
            params = dict(load_path_or_dict)
        else:
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)
        if self.averaged_policy is None:
            params.pop("averaged_policy", None)
        elif "averaged_policy" not in params:
            params["averaged_policy"] = self.averaged_policy.state_dict()
            self._n_averaged_policy_updates = 0  # its next update copies the policy, then averages
        super().set_parameters(params, exact_match, device)

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts = ["policy", "policy.optimizer", "policy.critic.optimizer", "policy.actor_optimizer"]
        if self.averaged_policy is not None:
            state_dicts.append("averaged_policy")
        return state_dicts, []

    #: How many off-policy phases of critic-only updates ``from_ppo`` gives a new critic before it steers the actor.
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

    @classmethod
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
        from stable_baselines3.common.vec_env import VecNormalize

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
        kwargs = {name: getattr(ppo, name) for name in cls.PPO_HYPERPARAMETERS if hasattr(ppo, name)}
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
            model.critic_warmup_updates = cls.FROM_PPO_WARMUP_PHASES * model.n_off_policy_updates
        model.policy.actor_target.load_state_dict(model.policy._online_deterministic_actor().state_dict())
        model.policy.optimizer.load_state_dict(ppo.policy.optimizer.state_dict())
        model.num_timesteps = ppo.num_timesteps
        model._n_updates = ppo._n_updates
        model._episode_num = ppo._episode_num
        return model

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfHMFP],
        path: str | pathlib.Path,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfHMFP:
        """Load an HMFP model saved with ``save`` (same arguments as SB3's ``BaseAlgorithm.load``)."""
        check_model_zip(path)
        try:
            data, _, _ = load_from_zip_file(path, device="cpu", custom_objects=custom_objects, load_data=True)
        except json.JSONDecodeError as error:
            raise ValueError(f"{path} is corrupt: its 'data' entry is not valid JSON ({error})") from None
        if data is None or "n_off_policy_updates" not in data:
            policy_class = (data or {}).get("policy_class")
            saved_by = getattr(policy_class, "__name__", "unknown")
            raise ValueError(
                f"{path} is not an HMFP model (its policy class is {saved_by}); load it with the algorithm that saved it"
            )
        return super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)


def _q_target_of(buffer: ReplayBuffer) -> str:
    """The Q target a replay buffer's samples give, in words: its kind, and for n-step returns their length and discount."""
    if isinstance(buffer, NStepReplayBuffer):
        return f"{type(buffer).__name__} of {buffer.n_steps}-step returns discounted by {buffer.gamma:g}"
    return f"{type(buffer).__name__} of 1-step transitions"


def polyak_update_foreach(params: Iterable[th.Tensor], target_params: Iterable[th.Tensor], tau: float) -> None:
    """
    SB3's ``polyak_update`` (``target <- (1 - tau) target + tau param``) as one ``torch._foreach_lerp_`` over all
    tensors, as PyTorch's own ``swa_utils.get_ema_multi_avg_fn`` does, instead of two in-place operations per
    tensor: the same average (up to float rounding), 0.08 ms instead of 0.37 ms over the walker's critics on one
    Intel Xeon thread (``benchmarks/NOTES.md``), and made twice per actor update.

    :param params: the online parameters
    :param target_params: the target parameters, in the same order, updated in place
    :param tau: the soft update coefficient, in [0, 1]
    """
    params, target_params = list(params), list(target_params)
    if len(params) != len(target_params):
        raise ValueError(f"polyak_update_foreach: {len(params)} parameters but {len(target_params)} targets")
    if params:
        with th.no_grad():
            th._foreach_lerp_(target_params, params, tau)


#: The quantile loss's pairwise temporaries on the CPU, kept between calls (per thread; the last shape only).
_pairwise_workspace = threading.local()
#: Above this many pairs a call allocates its own (its arithmetic outweighs the allocation; nothing large is kept).
_PAIRWISE_WORKSPACE_MAX_NUMEL = 1 << 22


def _pairwise_buffers(shape: th.Size, dtype: th.dtype, device: th.device) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """
    Three tensors of the quantile loss's pairwise shape, on the CPU the same ones from one call to the next. Fresh
    temporaries of that size (~2.4 MB each at the Hardcore screen's shapes) are above the C allocator's threshold
    for memory mapped apart: each update mapped them again and faulted in their pages, ~1,800 page faults a call,
    two thirds of the loss's CPU time in the kernel (``benchmarks/NOTES.md``). On a GPU, PyTorch's caching
    allocator already reuses memory, and a large call (above ``_PAIRWISE_WORKSPACE_MAX_NUMEL`` pairs) keeps nothing.
    """
    if device.type != "cpu" or th.Size(shape).numel() > _PAIRWISE_WORKSPACE_MAX_NUMEL:
        return tuple(th.empty(shape, dtype=dtype, device=device) for _ in range(3))  # type: ignore[return-value]
    key = (tuple(shape), dtype, device)
    cached = getattr(_pairwise_workspace, "buffers", None)
    if cached is None or cached[0] != key:
        with th.inference_mode(False):  # writable in and out of inference mode, whichever call made them
            cached = (key, tuple(th.empty(shape, dtype=dtype, device=device) for _ in range(3)))
        _pairwise_workspace.buffers = cached
    return cached[1]


class _QuantileHuberLoss(th.autograd.Function):
    """The quantile Huber loss and its gradient with respect to the current quantiles, from one pass (see below)."""

    @staticmethod
    def forward(ctx: Any, current_quantiles: th.Tensor, target_quantiles: th.Tensor) -> th.Tensor:
        n_quantiles = current_quantiles.shape[-1]
        taus = (th.arange(n_quantiles, device=current_quantiles.device, dtype=current_quantiles.dtype) + 0.5) / n_quantiles
        # delta = current - target, (batch, nets, quantiles, targets), split into its parts above and below 0: a pair
        # weighs 1 - tau where the current quantile is above the target, tau where it is below, and the Huber loss
        # and its derivative clip(delta, -1, 1) are the sums of theirs on the two parts. Sums over the targets
        # first, the weights after: no pairwise weight tensor and no comparison, in three reused buffers.
        current, target = current_quantiles.unsqueeze(-1), target_quantiles.unsqueeze(-2)
        shape = th.broadcast_shapes(current.shape, target.shape)
        delta, above, clipped = _pairwise_buffers(shape, th.result_type(current, target), current.device)
        th.sub(current, target, out=delta)
        th.clamp(delta, min=0.0, out=above)
        below = delta.clamp_(max=0.0).neg_()  # max(-delta, 0), over delta (exact, infinities included)
        th.clamp(above, max=1.0, out=clipped)
        grad_above = clipped.sum(dim=-1)
        huber_above = above.sub_(clipped, alpha=0.5).mul_(clipped).sum(dim=-1)  # Huber: c (x - c / 2)
        th.clamp(below, max=1.0, out=clipped)
        grad_below = clipped.sum(dim=-1)
        huber_below = below.sub_(clipped, alpha=0.5).mul_(clipped).sum(dim=-1)
        n_pairs = delta.numel()
        loss = ((1 - taus) * huber_above + taus * huber_below).sum() / n_pairs
        ctx.save_for_backward(((1 - taus) * grad_above - taus * grad_below).div_(n_pairs))
        return loss

    @staticmethod
    @th.autograd.function.once_differentiable
    def backward(ctx: Any, grad_output: th.Tensor) -> tuple[th.Tensor, None]:
        (grad,) = ctx.saved_tensors
        return grad_output * grad, None


def quantile_huber_loss(current_quantiles: th.Tensor, target_quantiles: th.Tensor) -> th.Tensor:
    """
    sb3-contrib's ``quantile_huber_loss(current_quantiles, target_quantiles, sum_over_quantiles=False)`` (TQC's critic
    loss: the mean over every pair of a current and a target quantile of ``|tau - 1{target < current}| *
    huber(target - current)``, with the quantile midpoints ``tau``), the same value and gradient up to float rounding,
    computed in one pass that gives the gradient from the forward pass, sums over the targets before weighting, and
    writes the pairwise numbers into three buffers kept from one call to the next on the CPU. At the Hardcore
    screen's shapes (batch 256, 2 networks × 25 quantiles, 46 kept targets: 589k pairs) on one Intel Xeon thread,
    ~3 ms of CPU a call against sb3-contrib's ~18–20, and no page faults against its ~1,300–1,800; in a Hardcore run,
    the loss went from 30% of training to 13% (``benchmarks/NOTES.md``). Only the current quantiles get a gradient;
    the targets are constants.

    :param current_quantiles: (batch, nets, quantiles)
    :param target_quantiles: (batch, 1, targets) or (batch, nets, targets), without gradient
    :return: the scalar loss
    """
    if target_quantiles.requires_grad:
        raise ValueError("quantile_huber_loss: the target quantiles must not require a gradient (they are constants)")
    if current_quantiles.ndim != 3 or target_quantiles.ndim != 3:
        raise ValueError(
            f"quantile_huber_loss: needs (batch, nets, quantiles) and (batch, 1 or nets, targets), got shapes "
            f"{tuple(current_quantiles.shape)} and {tuple(target_quantiles.shape)}"
        )
    return _QuantileHuberLoss.apply(current_quantiles, target_quantiles)


def _check_hyperparameters(params: dict[str, Any]) -> None:
    """Raise a ``ValueError`` naming the first impossible hyperparameter in ``params``."""

    def fail(name: str, requirement: str) -> None:
        raise ValueError(f"HMFP: {name} must be {requirement}, got {name}={params[name]!r}")

    positive_ints = ["n_steps", "batch_size", "n_epochs", "buffer_size", "off_policy_batch_size", "n_critics", "policy_delay"]
    for name in positive_ints:
        if not isinstance(params[name], (int, np.integer)) or params[name] < 1:
            fail(name, "an integer >= 1")
    if not isinstance(params["off_policy_n_steps"], (int, np.integer)) or params["off_policy_n_steps"] < 1:
        fail("off_policy_n_steps", "an integer >= 1")
    if params["off_policy_n_steps"] > 1 and params["replay_buffer_class"] is not None:
        fail("off_policy_n_steps", "1 with a replay_buffer_class of one's own (give that replay_buffer_kwargs)")
    if params["off_policy_n_steps"] > 1 and "n_steps" in (params["replay_buffer_kwargs"] or {}):
        raise ValueError(
            f"HMFP: off_policy_n_steps={params['off_policy_n_steps']} and replay_buffer_kwargs' "
            f"n_steps={params['replay_buffer_kwargs']['n_steps']} both set the n-step target's length: give one"
        )
    for name in ["n_off_policy_updates", "learning_starts", "critic_warmup_updates", "top_quantiles_to_drop_per_net"]:
        if not isinstance(params[name], (int, np.integer)) or params[name] < 0:
            fail(name, "an integer >= 0")
    if params["normalize_advantage"] and params["batch_size"] < 2:
        fail("batch_size", ">= 2 when normalize_advantage=True (a 1-sample advantage cannot be normalised)")
    if params["off_policy_batch_size"] > params["buffer_size"]:
        fail("off_policy_batch_size", f"<= buffer_size={params['buffer_size']}")
    for name in ["gamma", "gae_lambda", "tau"]:
        if not 0.0 <= params[name] <= 1.0:
            fail(name, "in [0, 1]")
    for name in ["learning_rate", "critic_learning_rate", "actor_learning_rate", "clip_range", "clip_range_vf"]:
        value = params[name]
        if value is not None and not callable(value) and not 0 < value < np.inf:
            fail(name, "a finite number > 0 (or a schedule)")
    for name in [
        "ent_coef",
        "vf_coef",
        "off_policy_actor_weight",
        "off_policy_kl_coef",
        "target_policy_noise",
        "target_noise_clip",
    ]:
        if not 0 <= params[name] < np.inf:
            fail(name, "a finite number >= 0")
    for name in ["max_grad_norm", "off_policy_max_grad_norm", "target_kl", "off_policy_target_kl"]:
        if params[name] is not None and not params[name] > 0:  # NaN fails too; inf means no limit
            fail(name, "> 0 or None")
    if params["off_policy_gamma"] is not None and not 0.0 <= params["off_policy_gamma"] <= 1.0:
        fail("off_policy_gamma", "in [0, 1] or None")
    if params["averaged_policy_tau"] is not None and not 0.0 < params["averaged_policy_tau"] <= 1.0:
        fail("averaged_policy_tau", "in (0, 1] or None")
    if params["mu_bound"] not in MU_BOUNDS:
        fail("mu_bound", f"one of {MU_BOUNDS}")
