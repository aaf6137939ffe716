"""How an HMFP model saves and loads: SB3's save format, with the averaged policy, the Q-critics' optimisers and checks."""

import io
import json
import pathlib
from typing import Any, TypeVar

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv

from sb3_hmfp.checkpoints import check_model_zip
from sb3_hmfp.hmfp import averaged_policy, replay

SelfModel = TypeVar("SelfModel", bound="Persistence")


class Persistence(BaseAlgorithm):
    """
    HMFP's part of SB3's ``save``/``load``: the replay buffer's save and checked load, the state dicts of the averaged
    policy and of the off-policy optimisers, the attributes left out, and a load that refuses what is not HMFP's.
    """

    save_replay_buffer = OffPolicyAlgorithm.save_replay_buffer

    def load_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        """
        SB3's ``load_replay_buffer``, refusing a buffer made for other spaces, another number of envs or another Q
        target (``off_policy_n_steps`` or n-step discount), which would load and then fail or silently mislead.

        :param path: the pickled replay buffer
        :param truncate_last_traj: passed on to SB3 (only used by ``HerReplayBuffer``, which HMFP refuses)
        """
        previous = self.replay_buffer
        OffPolicyAlgorithm.load_replay_buffer(self, path, truncate_last_traj)  # type: ignore[arg-type]
        problems = replay.loaded_buffer_problems(self.replay_buffer, previous, self.n_envs if self.env is not None else None)
        if problems:
            self.replay_buffer = previous
            raise ValueError(f"{path} is a replay buffer for another setting: {'; '.join(problems)}")

    def _excluded_save_params(self) -> list[str]:
        # The replay side's last observation belongs to the env of this process, like PPO's ``_last_obs``.
        return [
            *super()._excluded_save_params(),
            "critic_lr_schedule",
            "actor_lr_schedule",
            "critic_update",
            "_batch_norm_stats",
            "_replay_last_obs",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts = ["policy", "policy.optimizer", "policy.critic.optimizer", "policy.actor_optimizer"]
        if self.averaged_policy is not None:
            state_dicts.append("averaged_policy")
        return state_dicts, []

    def set_parameters(
        self,
        load_path_or_dict: str | pathlib.Path | io.BufferedIOBase | dict[str, dict],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """
        SB3's ``set_parameters``, where the weight average follows this model's ``averaged_policy_tau``, not the file's:
        a model that averages, given parameters saved without an average, starts its average at its next update.

        :param load_path_or_dict: a saved model (path or file-like) or a dictionary as ``get_parameters`` returns
        :param exact_match: whether every one of the model's parameter groups must be given (SB3's)
        :param device: where to load the file's tensors
        """
        if isinstance(load_path_or_dict, dict):
            params = load_path_or_dict
        else:
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)
        params, restart_average = averaged_policy.parameters_for(params, self.averaged_policy)
        if restart_average:
            self._n_averaged_policy_updates = 0  # its next update copies the policy, then averages
        super().set_parameters(params, exact_match, device)

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfModel],
        path: str | pathlib.Path,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfModel:
        """Load an HMFP model saved with ``save`` (same arguments as SB3's ``BaseAlgorithm.load``)."""
        check_model_zip(path)
        try:
            data, _, _ = load_from_zip_file(path, device="cpu", custom_objects=custom_objects, load_data=True)
        except json.JSONDecodeError as error:
            raise ValueError(f"{path} is corrupt: its 'data' entry is not valid JSON ({error})") from None
        if data is None or "n_off_policy_updates" not in data:
            saved_by = getattr((data or {}).get("policy_class"), "__name__", "unknown")
            raise ValueError(
                f"{path} is not an HMFP model (its policy class is {saved_by}); load it with the algorithm that saved it"
            )
        return super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)
