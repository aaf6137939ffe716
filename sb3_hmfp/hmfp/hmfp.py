"""HMFP: one actor trained by PPO's clipped surrogate and by DDPG's deterministic policy gradient."""

from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import ReplayBuffer, RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, get_parameters_by_name, polyak_update, update_learning_rate

from sb3_hmfp.hmfp import averaged_policy, replay
from sb3_hmfp.hmfp.critics import critic_variant
from sb3_hmfp.hmfp.from_ppo import FROM_PPO_WARMUP_PHASES, PPO_HYPERPARAMETERS
from sb3_hmfp.hmfp.from_ppo import from_ppo as continue_from_ppo
from sb3_hmfp.hmfp.hyperparameters import check_env_fits, check_hyperparameters, migrate_saved_attributes, renamed_parameters
from sb3_hmfp.hmfp.losses import frozen_parameters, polyak_update_foreach
from sb3_hmfp.hmfp.persistence import Persistence
from sb3_hmfp.hmfp.policies import CnnPolicy, HMFPPolicy, MlpPolicy, MultiInputPolicy, hmfp_policy_class
from sb3_hmfp.hmfp.trust_region import DPGTrustRegion, adapted_kl_coef

SelfHMFP = TypeVar("SelfHMFP", bound="HMFP")


class HMFP(Persistence, PPO):
    """
    Hybrid Model-Free Policy (HMFP): PPO and DDPG training one actor.

    Paper: "Environment Interaction of a Bipedal Robot using Model-Free Control Framework Hybrid off-Policy and
    on-Policy Reinforcement Learning Algorithm". Every rollout of the Gaussian policy is used twice: by PPO's
    clipped-surrogate epochs, and, through a replay buffer, by ``n_off_policy_updates`` DDPG updates in which a
    Q-critic regresses to r + gamma (1 - d) Q_targ(s', mu_targ(s')) and the *same* actor's mean mu_theta(s) ascends
    Q(s, mu_theta(s)). TD3's and TQC's critic options come on top; the reasons for each option and its default are in
    the documentation's algorithm page.

    :param policy: The policy model to use (MlpPolicy, CnnPolicy, MultiInputPolicy) or any SB3 ``ActorCriticPolicy``
    :param env: The environment to learn from (if registered in Gym, can be str); needs a ``Box`` action space
    :param learning_rate: PPO's learning rate (actor and value head), a float or a schedule (the paper's actor rate)
    :param n_steps: Number of steps to run for each environment per rollout (per update)
    :param batch_size: PPO minibatch size
    :param n_epochs: Number of PPO epochs per rollout
    :param gamma: Discount factor of PPO's GAE and, unless ``off_policy_gamma`` is given, of the Q target
    :param gae_lambda: GAE bias/variance trade-off
    :param clip_range: PPO clipping parameter epsilon, a float or a schedule
    :param clip_range_vf: Clipping of the value function (None: no clipping), a float or a schedule
    :param normalize_advantage: Whether to normalise PPO's advantages
    :param ent_coef: Entropy coefficient of the PPO loss
    :param vf_coef: Value-function coefficient of the PPO loss
    :param max_grad_norm: Maximum gradient norm of the PPO step
    :param use_sde: Whether to explore with gSDE: noise a function of the state, held over ``sde_sample_freq`` steps
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at rollout start)
    :param rollout_buffer_class: Rollout buffer class (None: chosen from the observation space)
    :param rollout_buffer_kwargs: Keyword arguments for the rollout buffer
    :param target_kl: Stop PPO's epochs early when their approximate KL exceeds this (None: no limit)
    :param critic_learning_rate: Learning rate of the Q-critic(s), a float or a schedule (paper: 2e-3)
    :param actor_learning_rate: Learning rate of the DPG actor step (its own Adam); None uses ``learning_rate``
    :param buffer_size: Replay buffer capacity, in transitions
    :param learning_starts: The off-policy updates start once the replay buffer holds this many transitions
    :param off_policy_batch_size: Minibatch size of each off-policy update
    :param tau: Polyak coefficient of the target networks (targ <- (1 - tau) targ + tau online)
    :param off_policy_gamma: Discount factor of the Q target (None: ``gamma``, one discount for both, as the paper)
    :param off_policy_n_steps: Steps of reward in the Q target (SB3's ``NStepReplayBuffer``; 1: one-step targets)
    :param n_off_policy_updates: Number of off-policy (DDPG) updates after each PPO update; 0 is plain PPO
    :param dpg_weight: Weight of the DPG actor loss -Q(s, mu_theta(s)); 0 leaves the actor to PPO
    :param critic_warmup_updates: The DPG actor step starts only after this many critic updates (0: from the first)
    :param dpg_kl_coef: Weight of the trust region KL(pi_ref || pi_theta) on the DPG step (0: none)
    :param dpg_target_kl: Target KL toward which the trust region's weight is adapted (None: a fixed weight)
    :param mu_bound: How mu_theta(s) is kept in the action bounds for the Q-gradient: "clip", "tanh" or "none"
    :param n_critics: Number of Q-networks (1: DDPG; 2: TD3's clipped double-Q); None: ``policy_kwargs``' or 1
    :param top_quantiles_to_drop_per_net: With the quantile critic (``n_quantiles``), TQC's target quantiles dropped
    :param policy_delay: The actor and the targets are updated once every ``policy_delay`` critic updates
    :param target_policy_noise: Std of the Gaussian noise added to the target action (TD3 smoothing; 0: DDPG)
    :param target_noise_clip: Limit of the absolute value of the target policy noise
    :param off_policy_max_grad_norm: Gradient-norm clipping of the critic and DPG actor steps (None: none, as DDPG)
    :param averaged_policy_tau: Polyak coefficient of the weight average that ``predict`` acts with (None: none)
    :param replay_buffer_class: Replay buffer class (None: ``ReplayBuffer``, ``DictReplayBuffer`` or ``NStepReplayBuffer``)
    :param replay_buffer_kwargs: Keyword arguments for the replay buffer
    :param stats_window_size: Window size for the rollout logging (number of episodes to average)
    :param tensorboard_log: The log location for tensorboard (None: no logging)
    :param policy_kwargs: Additional arguments for the policy on creation (``net_arch`` may name ``qf``)
    :param verbose: 0 no output, 1 info messages (such as device or wrappers used), 2 debug messages
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run ("auto": GPU if possible)
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    :param renamed: Earlier names of renamed parameters (``RENAMED_PARAMETERS``), accepted with a ``DeprecationWarning``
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
        dpg_weight: float = 1.0,
        critic_warmup_updates: int = 0,
        dpg_kl_coef: float = 0.0,
        dpg_target_kl: float | None = None,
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
        **renamed: Any,
    ):
        if renamed:  # the earlier names of renamed parameters, for one release
            given = renamed_parameters(renamed)
            dpg_weight = given.get("dpg_weight", dpg_weight)
            dpg_kl_coef = given.get("dpg_kl_coef", dpg_kl_coef)
            dpg_target_kl = given.get("dpg_target_kl", dpg_target_kl)
        if n_critics is None:
            n_critics = (policy_kwargs or {}).get("n_critics", 1)
        check_hyperparameters(locals())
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
        if self.env is not None:
            check_env_fits(self.action_space, self.n_envs, locals())
        self.critic_learning_rate = critic_learning_rate
        self.actor_learning_rate = actor_learning_rate
        self.buffer_size = buffer_size
        self.learning_starts = learning_starts
        self.off_policy_batch_size = off_policy_batch_size
        self.tau = tau
        self.off_policy_gamma = off_policy_gamma
        self.off_policy_n_steps = off_policy_n_steps
        self.n_off_policy_updates = n_off_policy_updates
        self.dpg_weight = dpg_weight
        self.critic_warmup_updates = critic_warmup_updates
        self.dpg_kl_coef = dpg_kl_coef
        self.dpg_target_kl = dpg_target_kl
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
        self._n_critic_updates = 0
        # Number of updates of the averaged policy so far (0: predict acts with the policy itself).
        self._n_averaged_policy_updates = 0
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        migrate_saved_attributes(self.__dict__)  # a model saved before the renames, being loaded
        super()._setup_model()
        self.critic_lr_schedule = FloatSchedule(self.critic_learning_rate)
        self.actor_lr_schedule = FloatSchedule(
            self.learning_rate if self.actor_learning_rate is None else self.actor_learning_rate
        )
        # Built from the hyperparameters at every set-up: ``load(path, off_policy_n_steps=...)`` sets up the model
        # again, and a buffer of the first set-up's kind would keep the saved target.
        self.replay_buffer = replay.make_replay_buffer(
            self.replay_buffer_class,
            self.replay_buffer_kwargs,
            self.buffer_size,
            self.observation_space,
            self.action_space,  # type: ignore[arg-type]
            self.n_envs,
            self.off_policy_n_steps,
            self.q_gamma,
            self.device,
        )
        self.critic_update = critic_variant(self.policy.n_quantiles, self.top_quantiles_to_drop_per_net)
        # Batch-norm running statistics (online, target) that every target update copies, found once as
        # SB3's TD3 does (empty for networks without batch norm); ``load`` fills these tensors in place.
        online_actor = self.policy._online_deterministic_actor()
        self._batch_norm_stats = [
            (get_parameters_by_name(online, ["running_"]), get_parameters_by_name(target, ["running_"]))
            for online, target in ((self.policy.critic, self.policy.critic_target), (online_actor, self.policy.actor_target))
        ]
        self.averaged_policy = None
        if self.averaged_policy_tau is not None:
            self.averaged_policy = averaged_policy.make_averaged_policy(self.policy)

    @property
    def q_gamma(self) -> float:
        """The discount of the Q target: ``off_policy_gamma``, or ``gamma`` when that is None."""
        return self.gamma if self.off_policy_gamma is None else self.off_policy_gamma

    # ------------------------------------------------------------------ rollouts (paper steps 3-4)

    def _init_callback(self, callback: MaybeCallback, progress_bar: bool = False) -> BaseCallback:
        # The replay feeder comes first, so that every transition is stored even when a user's callback stops
        # training at that step.
        if isinstance(callback, list):
            callback = CallbackList(callback)
        if callback is not None and not isinstance(callback, BaseCallback):
            callback = ConvertCallback(callback)
        callbacks: list[BaseCallback] = [replay.ReplayBufferFeeder()] + ([callback] if callback is not None else [])
        return super()._init_callback(CallbackList(callbacks), progress_bar)

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        resets = reset_num_timesteps or self._last_obs is None
        if resets:
            replay.end_stored_episodes(getattr(self, "replay_buffer", None))
        result = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        if resets or getattr(self, "_replay_last_obs", None) is None:
            # The replay side's s: the env's (unnormalised) first observations.
            self._replay_last_obs = replay.first_observation(self._last_obs, self._vec_normalize_env)  # type: ignore[arg-type]
        return result

    # ------------------------------------------------------------------ updates (paper steps 5-12)

    def train(self) -> None:
        """
        One HMFP update (paper steps 5-12): PPO's clipped-surrogate epochs on the rollout, then
        ``n_off_policy_updates`` critic updates on replay batches, each ``policy_delay``-th with a DPG actor step and
        the targets' Polyak step, then the averaged policy's step toward the updated policy.
        """
        # Steps 5-6: advantages from the rollout buffer, SB3's PPO update, unchanged.
        super().train()

        stored = self.replay_buffer.size() * self.replay_buffer.n_envs
        self.logger.record("train/replay_buffer_size", stored)
        if self.n_off_policy_updates > 0 and stored >= max(self.learning_starts, self.off_policy_batch_size):
            self.policy.set_training_mode(True)
            critic_lr = self.critic_lr_schedule(self._current_progress_remaining)
            actor_lr = self.actor_lr_schedule(self._current_progress_remaining)
            update_learning_rate(self.policy.critic.optimizer, critic_lr)
            update_learning_rate(self.policy.actor_optimizer, actor_lr)
            # The trust region's reference: the actor as PPO's epochs left it, frozen for this phase.
            trust_region = None
            if self.dpg_kl_coef > 0 and self.dpg_weight > 0:
                trust_region = DPGTrustRegion(self.policy._online_deterministic_actor())
            critic_losses, actor_losses, actor_qs, kls = [], [], [], []
            for _ in range(self.n_off_policy_updates):
                self._n_critic_updates += 1
                # Step 8: a batch from the replay buffer (normalised now if VecNormalize is used).
                batch = self.replay_buffer.sample(self.off_policy_batch_size, env=self._vec_normalize_env)

                # Step 9: y = r + gamma (1 - d) Q_targ(s', mu_targ(s')); ``dones`` excludes time-limit truncations.
                with th.no_grad():
                    next_actions = self.policy.target_critic_action(batch.next_observations)
                    if self.target_policy_noise > 0:  # TD3's target smoothing
                        noise = th.randn_like(next_actions) * self.target_policy_noise
                        noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                        next_actions = (next_actions + noise).clamp(-1.0, 1.0)
                    next_q = self.critic_update.next_q(self.policy.critic_target, batch.next_observations, next_actions)
                    # An n-step buffer gives each sample's discount gamma^k, as SB3's TD3 reads it.
                    discounts = getattr(batch, "discounts", None)
                    target_q = batch.rewards + (1 - batch.dones) * (self.q_gamma if discounts is None else discounts) * next_q

                # Step 10: the critic regresses to y.
                critic_loss = self.critic_update.loss(self.policy.critic(batch.observations, batch.actions), target_q)
                self.policy.critic.optimizer.zero_grad()
                critic_loss.backward()
                if self.off_policy_max_grad_norm is not None:
                    th.nn.utils.clip_grad_norm_(self.policy.critic.parameters(), self.off_policy_max_grad_norm)
                self.policy.critic.optimizer.step()
                critic_losses.append(critic_loss.item())

                if self._n_critic_updates % self.policy_delay == 0:
                    # Step 11: mu_theta (the mean of the actor PPO trains) ascends Q_phi(s, mu_theta(s)). Q_phi is
                    # differentiated through, not trained. Weight 0 or the critic's warm-up: the actor is PPO's alone.
                    if self.dpg_weight > 0 and self._n_critic_updates > self.critic_warmup_updates:
                        with frozen_parameters(self.policy.critic):
                            action, mean = self.policy.critic_action_and_mean(batch.observations, self.mu_bound)
                            actor_q = self.critic_update.actor_q(self.policy.critic, batch.observations, action)
                            actor_loss = -self.dpg_weight * actor_q.mean()
                            kl = th.zeros(())
                            if trust_region is not None:
                                kl = trust_region.kl(batch.observations, mean, self.policy.log_std)
                                actor_loss = actor_loss + self.dpg_kl_coef * kl
                            self.policy.actor_optimizer.zero_grad()
                            actor_loss.backward()
                        if self.off_policy_max_grad_norm is not None:
                            parameters = self.policy.deterministic_actor_parameters()
                            th.nn.utils.clip_grad_norm_(parameters, self.off_policy_max_grad_norm)
                        self.policy.actor_optimizer.step()
                        actor_losses.append(actor_loss.item())
                        actor_qs.append(actor_q.mean().item())
                        kls.append(kl.item())
                    # Step 12: Polyak averaging of both targets; batch-norm statistics are copied, as SB3's TD3 does.
                    polyak_update_foreach(self.policy.critic.parameters(), self.policy.critic_target.parameters(), self.tau)
                    polyak_update_foreach(
                        self.policy.deterministic_actor_parameters(), self.policy.actor_target.parameters(), self.tau
                    )
                    for online_stats, target_stats in self._batch_norm_stats:
                        polyak_update(online_stats, target_stats, 1.0)

            # PPO clips the gradient norm over every policy parameter: gradients left here would shrink its next steps.
            self.policy.critic.optimizer.zero_grad(set_to_none=True)
            self.policy.actor_optimizer.zero_grad(set_to_none=True)
            self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
            self.logger.record("train/critic_learning_rate", critic_lr)
            self.logger.record("train/actor_learning_rate", actor_lr)
            if actor_losses:
                self.logger.record("train/dpg_actor_loss", float(np.mean(actor_losses)))
                self.logger.record("train/actor_q", float(np.mean(actor_qs)))
                if trust_region is not None:
                    mean_kl = float(np.mean(kls))
                    self.logger.record("train/dpg_kl", mean_kl)
                    self.dpg_kl_coef = adapted_kl_coef(self.dpg_kl_coef, mean_kl, self.dpg_target_kl)
                    self.logger.record("train/dpg_kl_coef", self.dpg_kl_coef)
        self.logger.record("train/n_critic_updates", self._n_critic_updates)

        if self.averaged_policy is not None and self.averaged_policy_tau is not None:
            # The first step copies: the average starts from a trained policy (also one loaded by from_ppo).
            tau = 1.0 if self._n_averaged_policy_updates == 0 else self.averaged_policy_tau
            averaged_policy.update_averaged_policy(self.policy, self.averaged_policy, tau)
            self._n_averaged_policy_updates += 1

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict``, from the averaged policy once it has been updated (``averaged_policy_tau``)."""
        if self.averaged_policy is not None and self._n_averaged_policy_updates > 0:
            return self.averaged_policy.predict(observation, state, episode_start, deterministic)
        return super().predict(observation, state, episode_start, deterministic)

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

    #: How many off-policy phases of critic-only updates ``from_ppo`` gives a new critic before it steers the actor.
    FROM_PPO_WARMUP_PHASES = FROM_PPO_WARMUP_PHASES
    #: PPO's hyperparameters that ``from_ppo`` carries over (unless given again).
    PPO_HYPERPARAMETERS = PPO_HYPERPARAMETERS
    #: ``HMFP.from_ppo(ppo, env=None, vec_normalize=None, device="auto", **hmfp_kwargs)``: a trained PPO model continued
    #: as HMFP (``sb3_hmfp.hmfp.from_ppo.from_ppo``, whose docstring it shows).
    from_ppo = classmethod(continue_from_ppo)
