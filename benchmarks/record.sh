#!/usr/bin/env bash
# Runs a benchmark command and keeps what it printed, headed by the command and the machine:
#   bash benchmarks/record.sh env_overhead python benchmarks/env_overhead.py
# writes benchmarks/results/env_overhead.txt; eval/make_results.py puts it on the speed page.
set -euo pipefail
cd "$(dirname "$0")/.."
name=$1
shift
out=benchmarks/results/$name.txt
mkdir -p benchmarks/results
{
  echo "\$ $*"
  commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
  [ -z "$(git status --porcelain -- agents environments benchmarks/*.py 2>/dev/null)" ] || commit="$commit+changes"
  # The CPU's model and whether it has bfloat16 matmuls: machines differ, and a ratio holds for its own.
  cpu=$(grep -m1 "model name" /proc/cpuinfo 2>/dev/null | cut -d: -f2- | sed 's/^ *//' || true)
  # Its widest vector units: AVX2-only and AVX-512 machines run the same float32 code at different speeds.
  isa=$(grep -m1 "^flags" /proc/cpuinfo 2>/dev/null | grep -o -w -E "amx_bf16|avx512f|avx2" | sort -u | paste -sd, - || true)
  # Ask the interpreter the command runs under (a venv's), not whichever `python` is first on PATH.
  py=$1
  case "$(basename "$py")" in python*) ;; *) py=python3 ;; esac
  bf16=$("$py" -c 'import torch; print("with" if torch.ops.mkldnn._is_mkldnn_bf16_supported() else "without")' 2>/dev/null || echo "unknown")
  echo "# $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) CPU cores, ${cpu:-$(uname -m)} (${isa:-no AVX2}), $bf16 bfloat16 matmuls, commit $commit"
  "$@" 2>&1 | grep -v -i -E "warn|^\s*$|UserWarning|^USDT:|torch._dynamo hit config|^W[0-9]{4} "
} | tee "$out"
