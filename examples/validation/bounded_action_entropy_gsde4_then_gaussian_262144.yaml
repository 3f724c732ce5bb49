# Issue 11's study on validation tasks, twenty-second round: the action-entropy baseline with its
# bonus bounded (ActionEntropyBonusCallback(bounded=True): the density of the action squashed
# into the box), against the paper's form, in the twenty-first round's setting. The paper's
# form rewards a wider std without end (one 500k grid: std 2e6-4e18 at the end of its 40 runs on
# tasks 1,000,000-1,000,007; the gSDE-100 grid: float32 overflow in 14 runs), so the baseline may be weaker than it need be. The bar
# compares latent with each baseline at its best, so a bounded form that helps action entropy
# on these validation tasks is taken for it. The reference is the round-21 file with
# --methods action_entropy (the paper's form); both one folder each:
#   mkdir -p runs/conv22/ae-paper runs/conv22/ae-bounded
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/finding_gsde4_then_gaussian_262144.yaml --methods action_entropy --out runs/conv22/ae-paper --jobs 2
#   sb3-latent-bonus benchmark --preset paper --config examples/validation/bounded_action_entropy_gsde4_then_gaussian_262144.yaml --out runs/conv22/ae-bounded --jobs 2
methods: [action_entropy]
entropy_bounded: true
n_new: 6
seeds: 6
task_set: validation
total_steps: 262144
self_imitation: {n_updates: 64}
rollout_schedule: {n_steps: 128}
success_settings: {settings: {target_kl: 0.1}}
gaussian_on_success: {}
algo_kwargs: {use_sde: true, sde_sample_freq: 4, policy_kwargs: {log_std_init: -1.27}}
