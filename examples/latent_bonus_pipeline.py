"""The whole method at small scale: prior-task logs -> reward encoder -> latent bonus on a new task.

    python examples/latent_bonus_pipeline.py [--out runs/example] [--steps 50000]

1. Collect logs of 10 prior tasks of the pusher family (scripted, distractors re-laid per episode).
2. Train the multi-headed reward encoder and print what its bottleneck z encodes.
3. Train TRPO on a held-out new task with the latent bonus, refitting the VAE after every rollout.
4. Save the model and the bonus state side by side, and load them back.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from sb3_contrib import TRPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_latent_bonus as slb
from sb3_latent_bonus.envs.collect import collect_prior_tasks
from sb3_latent_bonus.envs.scripted import pusher_new_task_states
from sb3_latent_bonus.inspect_encoder import inspect_feature_map


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="runs/example")
    parser.add_argument("--steps", type=int, default=50_000, help="TRPO steps on the new task")
    args = parser.parse_args()
    out = Path(args.out)
    split = slb.task_split(n_prior=10, n_new=3)

    # 1. prior tasks
    collect_prior_tasks(out / "prior", split.prior, steps_per_task=20_000, method="scripted")
    dataset = slb.PriorTaskDataset(out / "prior")
    print(dataset)

    # 2. the encoder (the goal is left out of its input), and what z encodes. At this small
    #    scale (20k states per task, 15 epochs) o_0 carries about 60% of z's sensitivity; the
    #    CLI defaults (100k states, 60 epochs) reach about 88% (docs: "The multi-headed reward encoder").
    factors = dataset.factors  # the logs name their state factors
    assert factors is not None
    no_goal = [i for i in range(dataset.obs_shape[0]) if i not in factors["goal"]]
    net, _ = slb.train_encoder(dataset, input_indices=no_goal, epochs=15, progress=True)
    net.save(out / "encoder.pt")
    states = np.concatenate([log.obs[::10] for log in dataset.tasks])
    report = inspect_feature_map(
        net.feature_map(),
        states,
        factors,
        pusher_new_task_states(split.new),
        static=["goal"],
        interest="o_0",
        agent="pusher",
    )
    print(report.table())

    # 3. the latent bonus on a new task: one VecEnv wrapper + one callback
    venv = make_vec_env(slb.ENV_ID, n_envs=8, seed=0, env_kwargs={"task_id": split.new[0]})
    venv = slb.VecLatentEntropyBonus(venv, encoder=out / "encoder.pt", beta=0.1)
    model = TRPO("MlpPolicy", venv, n_steps=256, target_kl=0.02, seed=0, device="cpu")
    model.learn(args.steps, callback=slb.VAERetrainCallback())
    returns = [ep["r"] for ep in model.ep_info_buffer]
    print(f"task return of the last {len(returns)} episodes: mean {np.mean(returns):.3f}")

    # 4. save and resume with the same bonus
    model.save(out / "trpo.zip")
    venv.save_bonus(out / "trpo_bonus.pt")
    resumed_env = slb.VecLatentEntropyBonus.load(
        out / "trpo_bonus.pt", make_vec_env(slb.ENV_ID, n_envs=8, env_kwargs={"task_id": split.new[0]})
    )
    resumed = TRPO.load(out / "trpo.zip", env=resumed_env, device="cpu")
    print(f"resumed at {resumed.num_timesteps} steps, VAE refit {resumed_env.bonus_model.iteration} times")


if __name__ == "__main__":
    main()
