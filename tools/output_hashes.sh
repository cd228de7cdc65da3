#!/usr/bin/env bash
# Hashes of vplab's outputs for a fixed set of commands, one line per output:
# for checking that a refactoring changed no behaviour (run before and after,
# then diff). Timings are dropped (they differ run to run); everything else a
# command writes or prints is hashed: images, timings.json's parameters and
# statistics, the bench's metrics and recorded commands, --help texts, errors.
#   tools/output_hashes.sh [VPLAB_BINARY] > hashes.txt
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-$root/target/release/vplab}"
scenes="$root/../shared/scenes"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
lvp=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
[ -f "$lvp" ] && export VK_DRIVER_FILES="$lvp" VK_ICD_FILENAMES="$lvp"

small="--size 160x96 --indirect-size 64x64 --rsm-size 80x48 --frames 2 --warmup 1"
renders=(
  "direct:--technique direct --shadow-size 256"
  "direct-sun:--technique direct --shadow-size 256 --sun 0.3,-1,0.2:2"
  "direct-point:--technique direct --shadow-size 256 --point 0.28,0.45,0.28:0.4"
  "rsm:--technique rsm"
  "rsm-4x4-direct:--technique rsm --pattern 4x4 --split direct"
  "rsm-8x8-remap-coherent:--technique rsm --vpls 256 --pattern 8x8 --split remap --vpl-assign coherent"
  "rsm-2x2-random-unscaled:--technique rsm --pattern 2x2 --vpl-assign random --subset-weights unscaled"
  "rsm-paper-f32:--technique rsm --rsm-weights paper --rsm-offsets f32 --rsm-flux f32 --rsm-radius 0.3"
  "rsm-sun:--technique rsm --sun 0.3,-1,0.2:2"
  "rsm-point:--technique rsm --point 0.28,0.45,0.28:0.4 --pattern 2x2"
  "rsm-always:--technique rsm --interleave always --blur-sigma 0.8"
  "sii:--technique sii"
  "sii-2x4-remap-random:--technique sii --pattern 2x4 --split remap --vpl-assign random"
  "sii-4x4-grid-centres:--technique sii --pattern 4x4 --vpl-sampling grid --vpl-jitter false --splat-threshold 0"
  "sii-per-vpl-screen:--technique sii --vpls 64 --splat-draws per-vpl --splat-coverage screen --splat-depth-test false"
  "sii-texel-f32:--technique sii --vpl-disc-area texel --vpl-positions f32 --vpl-disc-scale 0.5"
  "sii-point:--technique sii --point 0.28,0.45,0.28:0.4"
  "sii-wide-spot-8x8:--technique sii --spot 0.28,0.5,0.28:0,-1,0:80:0.5 --pattern 8x8"
  "exhaustive:--technique exhaustive"
  "exhaustive-banded:--technique exhaustive --dispatch-evaluations 100000"
  "exhaustive-point:--technique exhaustive --point 0.28,0.45,0.28:0.4"
  "corner-rsm:--scene corner --technique rsm --upsample-normal-cos 0.5 --upsample-plane-tolerance 0.05"
  "gltf-cornell-sii:--scene $scenes/bevy_cornell_box/CornellBox.glb --technique sii --pattern 2x2"
  "gltf-building-rsm:--scene $scenes/vk_sample_building/subpass_scene_opaque.gltf --technique rsm --pattern 4x4 --split remap"
  "gltf-building-direct:--scene $scenes/vk_sample_building/subpass_scene_opaque.gltf --technique direct --exposure 2"
)

# timings.json without what varies from run to run (times, the device's
# name), sorted, as one line.
strip_timings() {
  python3 - "$1" <<'PY'
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if not (k.endswith("_ms") or k in ("ms", "render_s", "device"))}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
print(json.dumps(strip(json.load(open(sys.argv[1]))), sort_keys=True))
PY
}

hash_dir() { # NAME DIR
  for f in $(cd "$2" && find . -type f \( -name '*.exr' -o -name '*.png' \) | sort); do
    echo "$1 ${f#./} $(sha256sum < "$2/$f" | cut -c1-16)"
  done
  [ -f "$2/timings.json" ] && echo "$1 timings.json $(strip_timings "$2/timings.json" | sha256sum | cut -c1-16)"
}

for entry in "${renders[@]}"; do
  name="${entry%%:*}"; args="${entry#*:}"
  # shellcheck disable=SC2086
  "$bin" render $small $args --out "$work/$name" >"$work/$name.log" 2>&1
  echo "$name exit $?"
  hash_dir "$name" "$work/$name"
done

# Relative paths: the output names them.
(cd "$work" && "$bin" compare rsm/indirect.exr exhaustive/indirect.exr) > "$work/compare.txt" 2>&1
echo "compare exit $? $(sha256sum < "$work/compare.txt" | cut -c1-16)"

"$bin" bench --techniques rsm,sii --vpls 64,128 --patterns 1x1,2x2,4x4 --size 160x96 --indirect-size 64x64 \
  --rsm-size 80x48 --frames 2 --warmup 0 --out "$work/bench" -- --split remap >/dev/null 2>&1
echo "bench exit $?"
python3 - "$work/bench/results.csv" <<'PY'
import csv, hashlib, sys
timing = lambda c: "_ms" in c or "speedup" in c or c in ("render_s", "device", "driver")
for row in csv.DictReader(open(sys.argv[1])):
    kept = ",".join(f"{k}={v}" for k, v in row.items() if not timing(k))
    print(f"bench {row['id']} {hashlib.sha256(kept.encode()).hexdigest()[:16]}")
PY
hash_dir bench-reference "$work/bench/reference"

for h in "--help" "render --help" "bench --help" "view --help" "compare --help" "view --help-keys"; do
  # shellcheck disable=SC2086
  echo "help '$h' $("$bin" $h 2>&1 | sha256sum | cut -c1-16)"
done

# Refusals: the sentence and the exit status.
refusals=(
  "render --technique exhaustive --pattern 2x2"
  "render --technique sii --vpls 8 --pattern 4x4"
  "render --scene /nonexistent.gltf"
  "render --upsample-normal-cos 2"
  "render --technique rsm --rsm-offsets f16 --rsm-size 8192x8192 --rsm-radius 1 --size 16x16 --indirect-size 16x16"
  "render --technique bogus"
  "bench --frames 1"
)
for r in "${refusals[@]}"; do
  # shellcheck disable=SC2086
  out="$("$bin" $r --out "$work/refused" 2>&1)"
  echo "refusal '$r' exit $? $(echo "$out" | sha256sum | cut -c1-16)"
done
