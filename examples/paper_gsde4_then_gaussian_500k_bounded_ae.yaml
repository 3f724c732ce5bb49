# The action-entropy baseline in the 500k grid of examples/paper_gsde4_then_gaussian_500k.yaml
# (the same settings) with its bonus bounded: ActionEntropyBonusCallback(bounded=True), the
# density of the action squashed into the box, which a wider std cannot raise. From the
# twenty-second validation round (docs "Experiments"): the bounded form solves 6 of 36
# validation runs against the paper's form's 1, so the bar compares latent with it too (each
# baseline at its best). Its own folder (the run ids are action entropy's):
#   mkdir -p runs/paper-gsde4-then-gaussian-500k-action_entropy_bounded && cp docs/results/paper-trpo/encoder.pt runs/paper-gsde4-then-gaussian-500k-action_entropy_bounded/
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_gsde4_then_gaussian_500k_bounded_ae.yaml --out runs/paper-gsde4-then-gaussian-500k-action_entropy_bounded --jobs 2
methods: [action_entropy]
entropy_bounded: true
total_steps: 500000
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
