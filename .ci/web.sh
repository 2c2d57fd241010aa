#!/usr/bin/env bash
# The browser test of vrt's web build (issue 28), from a clean clone on a machine without a GPU:
# builds the page (`cargo xtask web`: wasm32 + wasm-bindgen + the 8 MB gzipped size check),
# renders the same scenes natively with `vrt render` (lavapipe), serves web/ on 127.0.0.1 and
# opens web/test.html in headless Chromium on its SwiftShader WebGPU adapter. The page renders
# the default scene at 128x96, times its frames, opens a truncated copy of the map (its
# loader's message must show and the default scene stay), renders the map (tests/data), and
# POSTs it all back; `cargo xtask compare` checks the pixels against the native PNGs (metric
# and tolerance: xtask/src/compare.rs). Installs chromium and the wasm32 target if missing.
#
# Every cargo call here has its own target dir (target/xtask for xtask, target/web for the wasm,
# both set by `cargo xtask`: .cargo/config.toml and xtask/src/main.rs), so it runs beside the
# native build and tests without waiting on target/'s lock or touching target/release.
set -euo pipefail
cd "$(dirname "$0")/.."
T0=$SECONDS
step() { echo "== $1 ($((SECONDS - T0)) s)"; }

step "tools"
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
if ! command -v chromium >/dev/null; then
  (apt-get update -qq && apt-get install -y -qq chromium) >/dev/null
fi
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
chmod 700 "$XDG_RUNTIME_DIR"

step "build the page"
cargo xtask web

step "native references (lavapipe)"
OUT=$(mktemp -d)
# The map: a CT scan (NRRD, i16), shown by its first picture (a DVR ramp). Not EMD-3197.map:
# its first picture, an isosurface, crashes Chromium 156's GPU process (SwiftShader, SIGSEGV,
# exit code 11) while the isosurface pipeline is built (docs/web.md).
MAP=${VRT_WEB_MAP:-BallBinary30x30x30.nrrd}
# CI (.ci/run) starts this script after `cargo test --workspace --release --no-run`, while the
# tests run in the foreground holding target/'s lock: the native binary is already built and
# used as it is; built here only when missing (a run of this script alone).
VRT=${VRT_BIN:-target/release/vrt}
if [ ! -x "$VRT" ]; then
  echo "web.sh: $VRT is missing: building it"
  cargo build --release --bin vrt
fi
"$VRT" render --width 128 --height 96 -o "$OUT/default.png"
"$VRT" render "tests/data/$MAP" --width 128 --height 96 -o "$OUT/map.png"
# The native frame time of the same view (median wall time of rendered-and-waited frames), on
# lavapipe and on the browser's own adapter: Chromium ships SwiftShader's Vulkan driver, and the
# native binary runs on it through that ICD file, so the page is also timed against native code
# on the same adapter (docs/web.md, Speed). Timings are reported, never asserted. llvmpipe runs
# with LLVM's optimisation passes, as a user's does: .ci/run sets GALLIVM_PERF=nopt for the tests'
# compiles, and with it the same frame takes about 2.4x longer (373 against 152 ms, docs/web.md).
native_ms() {
  env -u GALLIVM_PERF "$@" render --width 128 --height 96 --frames 6 -o "$OUT/frames.png" 2>"$OUT/frames.log" || { cat "$OUT/frames.log" >&2; return 0; }
  grep -E "^adapter" "$OUT/frames.log" >&2 || true
  sed -n 's/.*wall median \([0-9.]*\) ms.*/\1/p' "$OUT/frames.log" | head -1
}
LVP_MS=$(native_ms "$VRT")
SS_ICD=${VRT_SWIFTSHADER_ICD:-/usr/lib/chromium/vk_swiftshader_icd.json}
SS_MS=
if [ -f "$SS_ICD" ]; then
  SS_MS=$(VK_DRIVER_FILES=$SS_ICD native_ms "$VRT")
fi
echo "native frame time, 128x96: lavapipe ${LVP_MS:-?} ms, SwiftShader ${SS_MS:-?} ms"

step "headless Chromium (SwiftShader WebGPU)"
PORT=${VRT_WEB_PORT:-8765}
LIMIT=${VRT_WEB_TIMEOUT:-900}
# One browser run: the server exits once the page has POSTed its result (SwiftShader compiles the
# megakernel first). Returns 1 when no result came (the browser died, or the time limit passed).
browser_run() {
  rm -f "$OUT/result.json"
  cargo xtask serve --port "$PORT" --data tests/data --result "$OUT/result.json" &
  local server=$! browser
  for _ in $(seq 100); do (exec 3<>"/dev/tcp/127.0.0.1/$PORT") 2>/dev/null && break; sleep 0.2; done
  # The compositor on Vulkan (SwiftShader too) gives the WebGPU canvas a swap-chain backing
  # headless, so the page's canvas blit is checked as well (test.html).
  chromium --headless=new --no-sandbox --enable-unsafe-webgpu --use-webgpu-adapter=swiftshader \
    --enable-features=Vulkan --use-vulkan=swiftshader --use-angle=vulkan \
    --enable-logging=stderr --user-data-dir="$OUT/profile-$1" "http://127.0.0.1:$PORT/test.html?map=$MAP" >"$OUT/chromium-$1.log" 2>&1 &
  browser=$!
  for _ in $(seq "$LIMIT"); do
    kill -0 "$server" 2>/dev/null || break
    kill -0 "$browser" 2>/dev/null || { echo "web.sh: chromium exited before the page's result"; break; }
    sleep 1
  done
  kill "$browser" 2>/dev/null || true
  if kill -0 "$server" 2>/dev/null; then
    kill "$server" 2>/dev/null || true
    wait "$server" 2>/dev/null || true
    grep -a "CONSOLE\|GPU process" "$OUT/chromium-$1.log" | tail -20 || true
    return 1
  fi
  wait "$server" 2>/dev/null || true
  [ -s "$OUT/result.json" ]
}
# A second run only when the first gave no result at all (a browser that died): a result that
# does not match fails below, never retried.
if ! browser_run 1; then
  echo "web.sh: no result from the page (run 1); running the browser once more"
  browser_run 2 || { echo "web.sh: no result from the page within $LIMIT s (twice)" >&2; exit 1; }
fi

step "compare"
cargo xtask compare "$OUT/result.json" default="$OUT/default.png" canvas="$OUT/default.png" map="$OUT/map.png" \
  --expect-error "$MAP" --expect-error "truncated" \
  ${LVP_MS:+--native "lavapipe=$LVP_MS"} ${SS_MS:+--native "SwiftShader=$SS_MS"}
step "done"
