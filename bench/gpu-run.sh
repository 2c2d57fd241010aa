#!/usr/bin/env bash
# The one committed GPU run (issue 31): every pending benchmark row of this build, with a baseline
# build beside it on the same warm machine, in one device call. Whoever gets a GPU runs it first.
#
#   bench/gpu-run.sh BUILD_DIR BASE_DIR OUT_DIR [BUDGET_S]
#
# BUILD_DIR and BASE_DIR each hold a release `vrt` binary (and, optionally, the test binaries
# `gpu_errors` and `molecule_accel_bench` built by `cargo test --release --no-run`); OUT_DIR gets
# one `.md` per step (the markdown table `vrt bench` prints), `log.txt`, and
# `summary.md` (all tables in order, ready for BENCHMARKS.md). BUDGET_S (default 540) bounds the
# whole run: each step gets a `timeout`, and steps are skipped once the budget is spent, so the
# device call always returns what was measured. Step order = priority order.
#
# Device recipe (docs/testing.md): the loaders unpacked from `.gl/*.deb`, and
# VK_DRIVER_FILES pointing at the NVIDIA ICD. This script only runs binaries; it builds nothing.
set -uo pipefail
BUILD=${1:?BUILD_DIR}; BASE=${2:?BASE_DIR}; OUT=${3:?OUT_DIR}; BUDGET=${4:-540}
mkdir -p "$OUT"
START=$(date +%s)
LOG="$OUT/log.txt"; SUM="$OUT/summary.md"
: >"$LOG"; : >"$SUM"
left() { echo $(( BUDGET - ($(date +%s) - START) )); }

# step NAME LIMIT_S BIN ARGS... : one bench invocation, markdown to NAME.md, JSON to NAME.json.
step() {
  local name=$1 limit=$2 bin=$3; shift 3
  local l; l=$(left)
  if [ "$l" -lt 20 ]; then echo "SKIPPED $name (budget)" | tee -a "$LOG" "$SUM"; return; fi
  [ "$limit" -gt "$l" ] && limit=$l
  if [ ! -x "$bin" ]; then echo "SKIPPED $name (no $bin)" | tee -a "$LOG" "$SUM"; return; fi
  echo "== $name ($(date +%T), limit ${limit}s): $bin $*" | tee -a "$LOG"
  local t0; t0=$(date +%s)
  timeout "$limit" "$bin" "$@" >"$OUT/$name.md" 2>>"$LOG"
  local rc=$?
  { echo; echo "### $name"; echo; echo "\`$(basename "$(dirname "$bin")")/$(basename "$bin") $*\` rc=$rc, $(( $(date +%s) - t0 )) s"; echo; cat "$OUT/$name.md"; } >>"$SUM"
}

B="$BUILD/vrt"; A="$BASE/vrt"
F=(--frames 30 --warmup 5)
{ echo "# GPU run $(date -u +%FT%TZ)"; echo; "$B" info --gpu 2>&1 | head -40; } >>"$SUM"

# 1. The targets of issue 31 (big512: skipping, noskip vs the ceiling, lit, shadows, iso, colour,
#    pre-integration, cell walk), this build against the baseline.
step big512_build 150 "$B" bench --ceiling --counters --scene big512 "${F[@]}"
step big512_base 120 "$A" bench --scene big512 "${F[@]}"
# 1b. The work counters of the quick rows on this GPU, to compare with lavapipe's in
#     bench/counters.json (they should be equal: the counters do not depend on the adapter).
step quick_counters_json 60 "$B" bench --quick --frames 1 --warmup 0 --json
# 2. The thesis scenes (all effects + AO, 1024x768 and 2048x1536).
step thesis_build 90 "$B" bench --counters --scene thesis "${F[@]}"
step thesis_base 90 "$A" bench --scene thesis "${F[@]}"
# 3. 4K (target >= 250 fps with skipping).
step big512_4k_build 40 "$B" bench --scene big512_volume_1920 --width 3840 --height 2160 "${F[@]}"
step big512_4k_base 40 "$A" bench --scene big512_volume_1920 --width 3840 --height 2160 "${F[@]}"
# 4. Molecules (1M atoms ball-and-stick with shadows / AO).
step molecule_build 60 "$B" bench --scene molecule "${F[@]}"
step molecule_base 60 "$A" bench --scene molecule "${F[@]}"
# 5. Precision f32 against the f16 row.
step f32_build 40 "$B" bench --scene big512_volume_1920 --precision f32 "${F[@]}"
# 6. Workgroup shapes of the primary pass (VRT_WORKGROUP).
for wg in 16x8 8x16 16x16 32x4 8x4; do
  VRT_WORKGROUP=$wg step "wg_$wg" 30 "$B" bench --scene big512_volume_1920 "${F[@]}"
done
# 7. Large u8 maps: dense / bricked 1024³ and 2048³, 4096³ sparse (host memory: up to 64 GiB).
step big1024u8 90 "$B" bench --scene big1024u8 "${F[@]}"
step big2048u8 120 "$B" bench --scene big2048u8 "${F[@]}"
step big4096u8 150 "$B" bench --scene big4096u8 "${F[@]}"
# 8. The CPU side of the molecule BLAS (16-core Xeon; target <= 0.5 s for 1M spheres) and the
#    real out-of-memory test (an error, not a crash, and the renderer recovers).
for t in molecule_accel_bench gpu_errors; do
  bin=$(ls "$BUILD"/${t}-* 2>/dev/null | head -1)
  [ -z "$bin" ] && [ -x "$BUILD/$t" ] && bin="$BUILD/$t"
  if [ -n "$bin" ] && [ "$(left)" -gt 30 ]; then
    echo "== $t ($(date +%T))" | tee -a "$LOG"
    VRT_OOM_TEST=1 timeout 120 "$bin" --ignored --nocapture >"$OUT/$t.txt" 2>&1
    { echo; echo "### $t (rc=$?)"; echo; echo '```'; tail -40 "$OUT/$t.txt"; echo '```'; } >>"$SUM"
  else
    echo "SKIPPED $t" | tee -a "$LOG" "$SUM"
  fi
done
# 8b. The path tracer (issue 25): the 512³ synthetic as a scattering medium (albedo 0.8, 4
#     bounces, 1 spp a frame; spp/s = 1000 / ms), its denoised 1-spp frame, the thesis scene under
#     an environment light (1024x768). Then streamed storage (issue 30): a generated 2048³ u16
#     volume (16 GiB, the pyramid is built in host memory) through a 4 GiB brick cache: first
#     coarse picture and frames / ms to full refinement.
step path_build 150 "$B" bench --scene path "${F[@]}"
step stream_build 200 "$B" bench --stream-cache 4G --big 2048
# 9. Figures and movies end to end (issue 27): an 8K still with outlines, and a 360-frame 1080p
#    turntable as PNG frames (the device has no ffmpeg), both of the default scene; wall time.
timed() {
  local name=$1 limit=$2; shift 2
  if [ "$(left)" -lt "$limit" ]; then echo "SKIPPED $name (budget)" | tee -a "$LOG" "$SUM"; return; fi
  local t0; t0=$(date +%s%N)
  timeout "$limit" "$@" >"$OUT/$name.txt" 2>&1
  local rc=$?
  { echo; echo "### $name"; echo; echo "\`$*\` rc=$rc, $(( ($(date +%s%N) - t0) / 1000000 )) ms wall"; echo; echo '```'; tail -5 "$OUT/$name.txt"; echo '```'; } >>"$SUM"
}
timed figure_8k 60 "$B" render -o "$OUT/figure_8k.png" --width 7680 --height 4320 --outline-width 2
rm -f "$OUT/figure_8k.png"
timed movie_360 90 "$B" movie -o "$OUT/movie/" --frames 360 --width 1920 --height 1080
rm -rf "$OUT/movie"
echo "done in $(( $(date +%s) - START )) s" | tee -a "$LOG" "$SUM"
