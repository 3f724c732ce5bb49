"""The paper's experiments: aggregation of results across tasks and seeds (more to come)."""

from sb3_latent_bonus.experiments.aggregate import (
    iqm,
    probability_of_improvement,
    stratified_bootstrap_ci,
)

__all__ = ["iqm", "probability_of_improvement", "stratified_bootstrap_ci"]
