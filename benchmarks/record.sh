#!/usr/bin/env bash
# Runs a benchmark command and keeps what it printed, headed by the command and the machine:
#   bash benchmarks/record.sh env_overhead python benchmarks/env_overhead.py
# writes benchmarks/results/env_overhead.txt; benchmarks/make_results.py puts it in RESULTS.md.
set -euo pipefail
cd "$(dirname "$0")/.."
name=$1
shift
out=benchmarks/results/$name.txt
mkdir -p benchmarks/results
{
  echo "\$ $*"
  echo "# $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) CPU cores, $(python -c 'import platform; print(platform.processor() or platform.machine())')"
  "$@" 2>&1 | grep -v -i -E "warn|^\s*$|UserWarning"
} | tee "$out"
