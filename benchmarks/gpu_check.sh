#!/usr/bin/env bash
# One prepared check of the CUDA path, for a machine with a GPU, in one call of at most 8 minutes.
#
#   bash benchmarks/gpu_check.sh          # on a GPU: writes benchmarks/results/gpu_check.txt
#   bash benchmarks/gpu_check.sh --cpu    # its CPU half, the same steps shortened (the test suite runs it)
#
# 1. A Python whose torch sees the GPU: this one if it does, else a fresh venv with the project's
#    requirements (PyPI's Linux wheel of the pinned torch is a CUDA build). Where a machine already
#    has a CUDA torch but no network, the venv sees that torch (--system-site-packages) and the rest
#    comes from the wheels in $WHEELS (pip install --no-index --find-links).
# 2. configs/smoke.py trained on the device, resumed from its checkpoint, its policy rendered to MP4.
# 3. The update timed (benchmarks/update_speed.py: paired rounds, the device synchronized around each
#    timing) for K = 1, 5, 20 seeds, float32 and bfloat16, eager, one compiled graph and CUDA graphs,
#    against the compiled update on this machine's CPU in the same rounds; then whole training steps
#    (benchmarks/throughput.py) on the device.
# Each step has its own time limit (together 480 s where the Python already has what it needs; a venv
# to install adds up to 10 minutes), so a slow one leaves the rest of the log; the log names each
# step's exit status, and the script exits 1 if any step failed.
set -uo pipefail
cd "$(dirname "$0")/.."

DEVICE=cuda
if [[ "${1:-}" == "--cpu" ]]; then DEVICE=cpu; fi
PY=${PYTHON:-python3}
WORK=$(mktemp -d)
if [[ $DEVICE == cuda ]]; then LOG=benchmarks/results/gpu_check.txt; else LOG=${TMPDIR:-/tmp}/gpu_check_cpu.txt; fi
LOG=${GPU_CHECK_LOG:-$LOG}
mkdir -p "$(dirname "$LOG")"
: >"$LOG"
FAILED=0
export PYTHONUNBUFFERED=1

say() { echo "$*" | tee -a "$LOG"; }
step() {  # step NAME SECONDS COMMAND...: runs COMMAND under a limit, its output into the log.
  local name=$1 limit=$2
  shift 2
  say ""
  say "## $name (limit ${limit}s): $*"
  local start=$SECONDS
  timeout "$limit" "$@" 2>&1 | tee -a "$LOG"
  local rc=${PIPESTATUS[0]}
  say "## $name: exit $rc after $((SECONDS - start)) s"
  if [[ $rc != 0 ]]; then FAILED=1; fi
  return "$rc"
}

say "# GPU check, $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'), device $DEVICE"

if [[ $DEVICE == cuda ]]; then
  if ! "$PY" -c "import torch, sys; sys.exit(not torch.cuda.is_available())" 2>/dev/null; then
    say "this Python's torch sees no GPU: a fresh venv with a CUDA build of torch"
    step venv 300 "$PY" -m venv "$WORK/venv" && step install 300 "$WORK/venv/bin/pip" install -q -r requirements.txt
    PY=$WORK/venv/bin/python
  elif ! "$PY" -c "import dm_control, ml_collections, dm_env, imageio_ffmpeg, gymnasium" 2>/dev/null; then
    say "this Python's torch sees the GPU; the project's other requirements go into a venv beside it"
    grep -v '^torch' requirements.txt >"$WORK/requirements.txt"
    source=(-r "$WORK/requirements.txt")
    if [[ -n ${WHEELS:-} ]]; then source=(--no-index --find-links "$WHEELS" "${source[@]}"); fi
    step venv 120 "$PY" -m venv --system-site-packages "$WORK/venv" &&
      step install 300 "$WORK/venv/bin/pip" install -q "${source[@]}"
    PY=$WORK/venv/bin/python
  fi
  export MUJOCO_GL=${MUJOCO_GL:-egl}
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>&1 | tee -a "$LOG"
fi
step versions 30 "$PY" -c "import torch; print('torch', torch.__version__, 'cuda', torch.version.cuda, \
'available', torch.cuda.is_available(), torch.cuda.get_device_name(0) if torch.cuda.is_available() else '')"

RUN=$WORK/run
if [[ $DEVICE == cuda ]]; then STEPS=(400 800); else STEPS=(200 400); fi
common=(--config=configs/smoke.py "--config.device=$DEVICE" "--config.workdir=$RUN" --config.checkpoint_every=200
  --config.eval_every=200)
step train 60 "$PY" launch/run.py "${common[@]}" "--config.num_steps=${STEPS[0]}"
step resume 60 "$PY" launch/run.py "${common[@]}" "--config.num_steps=${STEPS[1]}"
if ! grep -q "Resumed" "$LOG"; then say "resume: no 'Resumed' line"; FAILED=1; fi
step render 45 "$PY" eval/render.py --ckpt "$RUN" --out "$WORK/smoke.mp4" --max-steps 50 --width 160 --height 120
if [[ -s $WORK/smoke.mp4 ]]; then say "render: $(stat -c %s "$WORK/smoke.mp4") bytes of MP4"; else FAILED=1; fi

if [[ $DEVICE == cuda ]]; then
  groups=(1:float32 1:float32:graph 1:float32:cudagraphs 5:float32:graph 20:float32:graph 20:bfloat16:graph
    1:float32:graph@cpu)
  step update_speed 210 "$PY" benchmarks/update_speed.py --device cuda --threads "$(nproc)" --groups "${groups[@]}" \
    --updates 50 --rounds 6
  step throughput 75 "$PY" benchmarks/throughput.py --device cuda --threads "$(nproc)" --no-sb3 \
    --tasks dmc:walker-walk --groups 1:float32 20:float32 --warmup 500 --chunk 100 --rounds 4
else
  step update_speed 240 "$PY" benchmarks/update_speed.py --device cpu --threads 1 --groups 1:float32 2:float32@cpu \
    --env dmc:cartpole-swingup --warmup 300 --updates 5 --rounds 2
fi

say ""
if [[ $FAILED == 0 ]]; then say "# GPU check: every step passed ($DEVICE)"; else say "# GPU check: a step FAILED ($DEVICE)"; fi
rm -rf "$WORK"
exit "$FAILED"
