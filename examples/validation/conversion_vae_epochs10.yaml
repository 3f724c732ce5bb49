# Issue 11's conversion study on validation tasks, twelfth round: the VAE's settings, a screen for
# finding the reward early (as the tenth round). The seventh round's setting
# (examples/validation/conversion_sil64_after128.yaml) with the VAE refitted for 10 epochs per
# rollout instead of 3, so the density follows the latents just visited faster and the bonus moves
# on from them sooner.
# Latent and the oracle (both bonuses are a VAE's density), at 102,400 steps per run (50 updates):
# compare their first successes up to 102,400 steps with the seventh round's runs, identical up to
# there except for the VAE.
#   mkdir -p runs/conv12/vae_epochs10 && cp docs/results/paper-trpo/encoder.pt runs/conv12/vae_epochs10/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_vae_epochs10.yaml --out runs/conv12/vae_epochs10 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
bonus_kwargs: {density_kwargs: {epochs: 10}}
