"""Helpers shared by several test modules (importable because ``tests`` is on pythonpath)."""

from __future__ import annotations

from pathlib import Path


def tiny_pusher_encoder(root: Path, steps: int = 600) -> Path:
    """A pusher encoder trained for a few steps on two scripted prior tasks (seconds)."""
    from sb3_latent_bonus import PriorTaskDataset, train_encoder
    from sb3_latent_bonus.envs.collect import collect_prior_tasks

    collect_prior_tasks(root / "prior", [0, 1], steps, method="scripted", n_jobs=1)
    net, _ = train_encoder(PriorTaskDataset(root / "prior"), hidden=(16,), epochs=1, steps_per_epoch=3)
    return net.save(root / "encoder.pt")
