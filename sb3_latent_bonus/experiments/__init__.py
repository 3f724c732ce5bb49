"""The paper's experiments: one table of methods, single runs, grids, aggregation and figures."""

from sb3_latent_bonus.experiments.aggregate import (
    iqm,
    probability_of_improvement,
    stratified_bootstrap_ci,
)

__all__ = ["iqm", "probability_of_improvement", "stratified_bootstrap_ci"]
