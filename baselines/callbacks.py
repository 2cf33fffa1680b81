"""Stable-Baselines3 callbacks of ``baselines.train`` (imports stable_baselines3)."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback


class StopOnSuccessRate(BaseCallback):
    """Stop training once ``evals`` evaluations in a row reached ``rate`` success.

    Use as ``EvalCallback(..., callback_after_eval=StopOnSuccessRate(1.0, 2))``: it reads
    the parent's ``evaluations_successes`` (from ``info["is_success"]``) after each
    evaluation.

    Args:
        rate: Success rate to reach, in ``(0, 1]``.
        evals: Evaluations in a row, >= 1.
        verbose: 1 prints a line when it stops.
    """

    def __init__(self, rate: float, evals: int = 2, verbose: int = 0) -> None:
        if not 0.0 < rate <= 1.0:
            raise ValueError(f"StopOnSuccessRate: rate must be in (0, 1], got {rate!r}")
        if not (isinstance(evals, int) and evals >= 1):
            raise ValueError(f"StopOnSuccessRate: evals must be an int >= 1, got {evals!r}")
        super().__init__(verbose)
        self.rate = rate
        self.evals = evals
        self.streak = 0

    def _on_step(self) -> bool:
        successes = getattr(self.parent, "evaluations_successes", [])
        if not successes:
            return True
        last = float(sum(successes[-1])) / max(len(successes[-1]), 1)
        self.streak = self.streak + 1 if last >= self.rate else 0
        if self.streak >= self.evals:
            if self.verbose:
                print(
                    f"stopping: {self.streak} evaluations in a row at success >= "
                    f"{self.rate:.2f} after {self.num_timesteps} steps"
                )
            return False
        return True
