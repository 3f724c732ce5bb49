# Issue 11's conversion study on validation tasks, twelfth round: the VAE's settings, a screen for
# finding the reward early (as the tenth round). The seventh round's setting
# (examples/validation/conversion_sil64_after128.yaml) with the VAE's decoder standard deviation
# 0.1 instead of 0.05: a coarser density, which tells apart only latents farther from each other,
# so the bonus rewards larger moves of the objects.
# Latent and the oracle (both bonuses are a VAE's density), at 102,400 steps per run (50 updates):
# compare their first successes up to 102,400 steps with the seventh round's runs, identical up to
# there except for the VAE.
#   mkdir -p runs/conv12/vae_std01 && cp docs/results/paper-trpo/encoder.pt runs/conv12/vae_std01/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_vae_std01.yaml --out runs/conv12/vae_std01 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
total_steps: 102400
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
bonus_kwargs: {density_kwargs: {decoder_std: 0.1}}
