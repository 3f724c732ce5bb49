# Issue 11's conversion study on validation tasks, with PPO, thirteenth round: larger PPO steps
# still. With learning_rate 1e-3 (conversion_ppo_sil256_lr1e3.yaml) PPO's clipping bound more
# often (a median of 9% of the ratios clipped, up to 22%) and each update moved the policy little
# more than with 3e-4 (approximate KL 0.007 against 0.005; TRPO's: 0.015). This widens the clip as
# well: clip_range 0.4 instead of SB3's 0.2, with learning_rate 1e-3, the same for every method;
# otherwise conversion_ppo_sil256_seeds8.yaml, on its seeds 0-3.
#   mkdir -p runs/conv13/ppo_sil256_lr1e3_clip04 && cp docs/results/paper-trpo/encoder.pt runs/conv13/ppo_sil256_lr1e3_clip04/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil256_lr1e3_clip04.yaml --out runs/conv13/ppo_sil256_lr1e3_clip04 --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 4
task_set: validation
self_imitation: {n_updates: 256}
algo_kwargs: {learning_rate: 0.001, clip_range: 0.4}
