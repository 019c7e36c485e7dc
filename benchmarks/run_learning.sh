#!/usr/bin/env bash
# The learning benchmark behind RESULTS.md, in two lanes side by side (one torch thread each):
#   bash benchmarks/run_learning.sh                # all three groups
#   bash benchmarks/run_learning.sh sspg           # one group (sspg, sac or gaussian); sspg took 22 minutes here
# Groups: sspg = SSPG with its defaults; sac = the SAC baseline (both in benchmarks/results/learn/);
# gaussian = SSPG with entropy_estimator='gaussian', the authors' code's closed-form entropy
# (benchmarks/results/learn_sspg_gaussian_entropy/; one seed on cartpole-swingup).
# Every run: lr 1e-3 for actor and critic (at the default 3e-4, a first try of both agents was
# still far from the InvertedPendulum bar at 14k steps; that run was not kept), all else default.
set -euo pipefail
cd "$(dirname "$0")/.."
groups=("$@")
[ ${#groups[@]} -eq 0 ] && groups=(sspg sac gaussian)
out=benchmarks/results/learn
variant=benchmarks/results/learn_sspg_gaussian_entropy
mkdir -p "$out/logs" "$variant/logs"
common=(--set actor_lr=1e-3 critic_lr=1e-3)
ip=(--env gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 --eval-every 2000)
cartpole=(--env dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500)
gaussian=("entropy_estimator='gaussian'")
has() { [[ " ${groups[*]} " == *" $1 "* ]]; }
(
  if has sspg; then
    python benchmarks/learn.py "${ip[@]}" --agent sspg --seeds 0 1 2 "${common[@]}" --out "$out" >"$out/logs/sspg-ip.log" 2>&1
    python benchmarks/learn.py "${cartpole[@]}" --agent sspg --seeds 0 "${common[@]}" --out "$out" >"$out/logs/sspg-cartpole-seed0.log" 2>&1
  fi
  if has gaussian; then
    python benchmarks/learn.py "${ip[@]}" --agent sspg --seeds 0 1 2 "${common[@]}" "${gaussian[@]}" --out "$variant" >"$variant/logs/sspg-ip.log" 2>&1
  fi
) &
(
  if has sspg; then
    python benchmarks/learn.py "${cartpole[@]}" --agent sspg --seeds 1 2 "${common[@]}" --out "$out" >"$out/logs/sspg-cartpole-seed1-2.log" 2>&1
  fi
  if has sac; then
    python benchmarks/learn.py "${ip[@]}" --agent sac --seeds 0 1 2 "${common[@]}" --out "$out" >"$out/logs/sac-ip.log" 2>&1
    python benchmarks/learn.py "${cartpole[@]}" --agent sac --seeds 0 1 2 "${common[@]}" --out "$out" >"$out/logs/sac-cartpole.log" 2>&1
  fi
  if has gaussian; then
    python benchmarks/learn.py "${cartpole[@]}" --agent sspg --seeds 0 "${common[@]}" "${gaussian[@]}" --out "$variant" >"$variant/logs/sspg-cartpole-seed0.log" 2>&1
  fi
) &
wait
python -m eval.results.studies.learning "$out" | tee "$out/table.md"
python -m eval.results.studies.learning "$variant" | tee "$variant/table.md"
