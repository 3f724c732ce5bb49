# Issue 11's rerun of the paper grid at 500k steps per run (the most the issue allows): the
# `paper` preset (TRPO, all seven methods, 10 new tasks x 5 seeds) with the budget tripled.
# 350 runs of about 75 s, two at a time: about 4 hours on 2 cores; resumable, so it can run
# over several sittings. Reuse the paper grid's encoder instead of collecting and training again:
#   mkdir -p runs/paper-500k && cp docs/results/paper-trpo/encoder.pt runs/paper-500k/
#   sb3-latent-bonus benchmark --preset paper --config examples/paper_500k.yaml --out runs/paper-500k
total_steps: 500000
