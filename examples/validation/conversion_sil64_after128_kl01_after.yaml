# Issue 11's conversion study on validation tasks, fourteenth round: a TRPO step of target_kl 0.1
# from the first success on, twice conversion_sil64_after128_kl005_after.yaml's, to see whether
# its small gain for both methods grows with the step. SettingsOnSuccess takes it only from the
# rollout after the first successful episode, the same for every method; every run matches the
# seventh round's setting (conversion_sil64_after128.yaml) step for step up to its first success.
#   mkdir -p runs/conv14/sil64_after128_kl01_after && cp docs/results/paper-trpo/encoder.pt runs/conv14/sil64_after128_kl01_after/
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/conversion_sil64_after128_kl01_after.yaml --out runs/conv14/sil64_after128_kl01_after --jobs 2
methods: [latent, oracle]
n_new: 6
seeds: 6
task_set: validation
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
