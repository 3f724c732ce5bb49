# "Does the latent bonus solve held-out tasks within 500k steps?" (issue 5's second bar).
# The paper preset's settings (bonus beta 0.1, off at 10% success), latent and the oracle,
# one seed per new task, 500k TRPO steps per run.
# Reuse the paper grid's encoder instead of collecting and training again:
#   mkdir -p runs/solve && cp runs/paper/encoder.pt runs/solve/
#   sb3-latent-bonus benchmark --preset paper --config examples/solve_500k.yaml --out runs/solve
methods: [latent, oracle]
seeds: 1
total_steps: 500000
