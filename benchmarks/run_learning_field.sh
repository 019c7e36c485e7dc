#!/usr/bin/env bash
# The learning bars of RESULTS.md ("Does it learn?") under the field's protocol, the default since the
# protocol issue: no update before the uniform-random phase ends (agent.min_replay unset = start_steps).
# SSPG and SAC with their shipped defaults (alpha learned, compiled update, float32), three seeds as one group
# each, the bars' settings of benchmarks/run_learning.sh (lr 1e-3; InvertedPendulum-v5 20k steps with 1000
# random, cartpole-swingup 50k with 5000 random):
#   bash benchmarks/run_learning_field.sh          # both agents, one after the other, one torch thread
#   bash benchmarks/run_learning_field.sh sac      # one agent
# Logs: benchmarks/results/learn_field/ (checkpoints removed before committing).
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results/learn_field
mkdir -p "$out/logs"
agents=("$@")
[ ${#agents[@]} -eq 0 ] && agents=(sspg sac)
common=(--set actor_lr=1e-3 critic_lr=1e-3 --group --seeds 0 1 2 --threads 1 --out "$out")
ip=(--env gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 --eval-every 2000)
cartpole=(--env dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500)
for agent in "${agents[@]}"; do
  python benchmarks/learn.py "${ip[@]}" --agent "$agent" "${common[@]}" >"$out/logs/$agent-ip.log" 2>&1
  python benchmarks/learn.py "${cartpole[@]}" --agent "$agent" "${common[@]}" >"$out/logs/$agent-cartpole.log" 2>&1
done
python -m eval.results.studies.learning "$out" | tee "$out/table.md"
