#!/usr/bin/env bash
# The learning bars of RESULTS.md ("Does it learn?") rerun with the compiled update, the default since the
# float32 speed issue (agents/compiled.py): SSPG and SAC, three seeds as one group each, the same settings
# as benchmarks/run_learning.sh (lr 1e-3, InvertedPendulum-v5 20k steps, cartpole-swingup 50k), float32,
# in two lanes side by side (one torch thread each):
#   bash benchmarks/run_learning_compiled.sh
# Logs: benchmarks/results/learn_compiled/ (checkpoints removed before committing).
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results/learn_compiled
mkdir -p "$out/logs"
common=(--set actor_lr=1e-3 critic_lr=1e-3 --group --seeds 0 1 2 --out "$out")
ip=(--env gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 --eval-every 2000)
cartpole=(--env dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500)
for agent in sspg sac; do
  (
    python benchmarks/learn.py "${ip[@]}" --agent "$agent" "${common[@]}" >"$out/logs/$agent-ip.log" 2>&1
    python benchmarks/learn.py "${cartpole[@]}" --agent "$agent" "${common[@]}" >"$out/logs/$agent-cartpole.log" 2>&1
  ) &
done
wait
python -m eval.results.studies.learning "$out" | tee "$out/table.md"
