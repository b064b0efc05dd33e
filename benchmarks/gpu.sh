#!/usr/bin/env bash
# GPU benchmark batch: full resolution beside foveated settings, same run, same machine.
#   benchmarks/gpu.sh SCENE_DIR OUT_DIR
# Quest 3 per-eye size (2064 x 2208); once with the headset's field of view, once with the scene
# camera's (the issue's reference table used the latter).
set -uo pipefail
scene=${1:?scene dir}; out=${2:?out dir}
mkdir -p "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | tee "$out/gpu.txt"
run() { name=$1; shift; echo "== $name: $*"; python3 -m fovray.cli bench "$scene" --preset quest3 "$@" --json > "$out/$name.json" && python3 - "$out/$name.json" <<'PY'
import json, sys
from fovray.bench import format_table
d = json.load(open(sys.argv[1])); print(format_table(d["rows"], d["header"]))
PY
}
F=${FRAMES:-50}
run hmd_a1        --ratios 0.5,0.25,0.1 --alpha 1 --blur 0 --frames $F --diagnose
run hmd_a1_rows   --ratios 0.5,0.25,0.1 --alpha 1 --blur 0 --frames $F --tile none
run hmd_mar       --ratios 0.5,0.25,0.1 --alpha mar --blur 1 --frames $F
run scenefov_a1   --vfov 29.395 --ratios 0.5,0.25,0.1 --alpha 1 --blur 0 --frames $F
for b in sah lbvh; do run bvh_$b --ratios 0.25 --alpha 1 --blur 0 --frames $F --bvh $b; done
