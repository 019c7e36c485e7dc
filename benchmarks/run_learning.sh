#!/usr/bin/env bash
# The learning benchmark behind RESULTS.md, in two lanes side by side (about 1.5 hours on 2 cores):
#   bash benchmarks/run_learning.sh
# Every run: lr 1e-3 for actor and critic (at the default 3e-4, a first try of both agents was
# still far from the InvertedPendulum bar at 14k steps; that run was not kept), all else default.
# SSPG with its paper defaults ran one seed on cartpole-swingup: the session's compute went to
# three seeds of the sample-entropy variant instead (see RESULTS.md).
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results/learn
variant=benchmarks/results/learn_sspg_sample_entropy
mkdir -p "$out/logs" "$variant/logs"
common=(--set actor_lr=1e-3 critic_lr=1e-3)
ip=(--env gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 --eval-every 2000)
cartpole=(--env dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500)
sample=("entropy_estimator='sample'")
(
  python benchmarks/learn.py "${ip[@]}" --agent sspg --seeds 0 1 2 "${common[@]}" --out "$out"
  python benchmarks/learn.py "${cartpole[@]}" --agent sspg --seeds 0 "${common[@]}" --out "$out"
  python benchmarks/learn.py "${ip[@]}" --agent sspg --seeds 0 1 2 "${common[@]}" "${sample[@]}" --out "$variant"
) > "$out/logs/lane1.log" 2>&1 &
(
  python benchmarks/learn.py "${ip[@]}" --agent sac --seeds 0 1 2 "${common[@]}" --out "$out"
  python benchmarks/learn.py "${cartpole[@]}" --agent sac --seeds 0 1 2 "${common[@]}" --out "$out"
  python benchmarks/learn.py "${cartpole[@]}" --agent sspg --seeds 0 1 2 "${common[@]}" "${sample[@]}" --out "$variant"
) > "$out/logs/lane2.log" 2>&1 &
wait
python benchmarks/learn_table.py "$out" | tee "$out/table.md"
python benchmarks/learn_table.py "$variant" | tee "$variant/table.md"
