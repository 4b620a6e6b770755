#!/bin/bash
# Regenerates LC-Net's shipped model (tools/lcnet/models/) deterministically:
#   1. training data from the simulator (lvi_lcnet_dataset; scenarios and seeds disjoint from the
#      evaluation ones: campus seed 1, tunnel, from_trajectory on KITTI 00),
#   2. training (train.py: fixed seeds, deterministic algorithms, one thread),
#   3. ONNX export with the reference sample for the C++ tests (export.py).
# Usage: tools/lcnet/reproduce.sh BUILD_DIR [WORK_DIR]
#   BUILD_DIR  a CMake build folder with the lvi_lcnet_dataset target built
#   WORK_DIR   scratch folder for data and checkpoints (default /tmp/lcnet_work)
# Environment: LCNET_EPOCHS (default 24), LCNET_ABLATION=1 also trains the Table II ablation
# (without L_ce, without L_reg) and evaluates all three on the evaluation sequences.
# Runs on Debian's /usr/bin/python3 (python3-torch 1.13, python3-onnx, python3-numpy).
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
BUILD="${1:?usage: reproduce.sh BUILD_DIR [WORK_DIR]}"
WORK="${2:-/tmp/lcnet_work}"
TOOL="$BUILD/examples/lvi_lcnet_dataset/lvi_lcnet_dataset"
KITTI="${LVI_DATA_DIR:-$ROOT/../shared/data}/trajectories/kitti_gt"
PY=/usr/bin/python3
EPOCHS="${LCNET_EPOCHS:-24}"
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 PYTHONHASHSEED=0
[ -x "$TOOL" ] || { echo "build the lvi_lcnet_dataset target in $BUILD first" >&2; exit 2; }
mkdir -p "$WORK/data"

gen() {  # name, then lvi_lcnet_dataset arguments
  local name=$1; shift
  [ -f "$WORK/data/$name/spec.txt" ] || "$TOOL" "$@" --out "$WORK/data/$name" 2>/dev/null
}
# Training sequences.
gen parking_s2      --scenario parking --seed 2 --stride 2
gen parking_s3_hdl  --scenario parking --seed 3 --lidar hdl64e --stride 2
gen parking_s4_os1  --scenario parking --seed 4 --lidar os1_64 --stride 2
gen campus_s2       --scenario campus --seed 2 --stride 5
gen campus_s3_hdl   --scenario campus --seed 3 --lidar hdl64e --stride 5
gen campus_s4_os1   --scenario campus --seed 4 --lidar os1_64 --stride 5
gen kitti05_s2      --scenario from_trajectory --trajectory "$KITTI/05.txt" --seed 2 --stride 5
gen kitti06_s3      --scenario from_trajectory --trajectory "$KITTI/06.txt" --seed 3 --stride 5
TRAIN="parking_s2 parking_s3_hdl parking_s4_os1 campus_s2 campus_s3_hdl campus_s4_os1 kitti05_s2 kitti06_s3"
# Evaluation sequences (never trained on).
gen eval_campus     --scenario campus --seed 1 --stride 5
gen eval_tunnel     --scenario tunnel --seed 1 --stride 5
gen eval_kitti00    --scenario from_trajectory --trajectory "$KITTI/00.txt" --seed 1 --stride 5
EVAL="eval_campus eval_tunnel eval_kitti00"

paths() { for n in "$@"; do echo -n "$WORK/data/$n "; done; }
$PY "$HERE/train.py" --data $(paths $TRAIN) --epochs "$EPOCHS" --out "$WORK/lcnet_full.pt" | tee "$WORK/train_full.log"
$PY "$HERE/export.py" --checkpoint "$WORK/lcnet_full.pt" --out "$HERE/models" --sample "$WORK/data/parking_s2"
if [ "${LCNET_ABLATION:-0}" = 1 ]; then
  AEPOCHS="${LCNET_ABLATION_EPOCHS:-$EPOCHS}"
  $PY "$HERE/train.py" --data $(paths $TRAIN) --epochs "$AEPOCHS" --no-ce --out "$WORK/lcnet_no_ce.pt" | tee "$WORK/train_no_ce.log"
  $PY "$HERE/train.py" --data $(paths $TRAIN) --epochs "$AEPOCHS" --no-reg --out "$WORK/lcnet_no_reg.pt" | tee "$WORK/train_no_reg.log"
  for c in full no_ce no_reg; do
    $PY "$HERE/evaluate.py" --checkpoint "$WORK/lcnet_$c.pt" --data $(paths $EVAL)
  done | tee "$WORK/ablation.txt"
fi
