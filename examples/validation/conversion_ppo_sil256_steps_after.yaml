# Issue 11's conversion study on validation tasks, with PPO, fourteenth round: larger PPO steps
# only from the first success on. In the thirteenth round learning_rate 1e-3 with clip_range 0.4
# from the start made each update move the policy far more (approximate KL 0.03 against 0.005) and
# the diagnosed run climb higher, but the oracle found the reward in half as many runs. Here
# SettingsOnSuccess takes both only from the rollout after the first successful episode, the same
# for every method; otherwise conversion_ppo_sil256_seeds8.yaml, whose runs this one's match step
# for step up to the first success.
#   mkdir -p runs/conv14/ppo_sil256_steps_after && cp docs/results/paper-trpo/encoder.pt runs/conv14/ppo_sil256_steps_after/
#   sb3-latent-bonus benchmark --preset paper-ppo --config examples/validation/conversion_ppo_sil256_steps_after.yaml --out runs/conv14/ppo_sil256_steps_after --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 8
task_set: validation
self_imitation: {n_updates: 256}
success_settings: {settings: {learning_rate: 0.001, clip_range: 0.4}}
