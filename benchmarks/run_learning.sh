#!/usr/bin/env bash
# The learning benchmark behind RESULTS.md: SSPG and SAC, 3 seeds each, two processes side by side.
#   bash benchmarks/run_learning.sh     (about an hour on 2 CPU cores)
# Both agents get the same settings: lr 1e-3 for actor and critic (3e-4 left both short of the
# bar on InvertedPendulum-v5 in 20k steps, see RESULTS.md), everything else at its default.
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results/learn
mkdir -p "$out/logs"
for agent in sspg sac; do
  (
    python benchmarks/learn.py --env gym:InvertedPendulum-v5 --agent "$agent" --steps 20000 \
      --start-steps 1000 --eval-every 2000 --seeds 0 1 2 --set actor_lr=1e-3 critic_lr=1e-3 --out "$out"
    python benchmarks/learn.py --env dmc:cartpole-swingup --agent "$agent" --steps 50000 \
      --start-steps 5000 --eval-every 2500 --seeds 0 1 2 --set actor_lr=1e-3 critic_lr=1e-3 --out "$out"
  ) > "$out/logs/$agent.log" 2>&1 &
done
wait
python benchmarks/learn_table.py "$out" | tee "$out/table.md"

# SSPG with the squashed policy's sample entropy instead of the closed-form Gaussian one.
variant=benchmarks/results/learn_sspg_sample_entropy
mkdir -p "$variant/logs"
python benchmarks/learn.py --env gym:InvertedPendulum-v5 --agent sspg --steps 20000 --start-steps 1000 \
  --eval-every 2000 --seeds 0 1 2 --set actor_lr=1e-3 critic_lr=1e-3 "entropy_estimator='sample'" \
  --out "$variant" > "$variant/logs/sspg.log" 2>&1
python benchmarks/learn_table.py "$variant" | tee "$variant/table.md"
