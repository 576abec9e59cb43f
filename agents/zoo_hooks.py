"""rl-baselines3-zoo (rl-zoo3) hooks for training cablegym's residual policies with rl-zoo3.

rl-zoo3 builds its models from a hyperparameter file (``agents/configs/rl_zoo3/ppo.yml``) and
takes callbacks by import path; `ZeroInitActor` is the one step of `agents.train` that its
hyperparameters cannot express: the actor's last layer starts at zero, so that training starts
from the base controller alone (a zero residual). Run rl-zoo3 from the repository root, where
``agents`` is importable.
"""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

from agents.train import zero_init_actor


class ZeroInitActor(BaseCallback):
    """Zeroes the actor's last layer (and sets its log std when ``log_std`` is given) when
    training starts, as `agents.train` does when it builds a model. Only a training run that
    starts from scratch should use it: a run continued from a trained agent would lose its
    actor."""

    def __init__(self, log_std: float | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.log_std = log_std

    def _on_training_start(self) -> None:
        zero_init_actor(self.model, self.log_std)

    def _on_step(self) -> bool:
        return True
