#!/usr/bin/env bash
# CI for the Python package: builds the `vrt` wheel with maturin (reusing the workspace's
# target/ directory, so the Rust crates built by `cargo test --release` are not rebuilt),
# installs it into a fresh venv and runs the pytest suite on whatever adapter wgpu finds
# (lavapipe in CI: .ci/run installs it before calling this). Exits non-zero on any failure.
#
#   .ci/python.sh          build the wheel, then test it
#   .ci/python.sh deps     only the venv and the Python packages (into target/ci-python)
#   .ci/python.sh build    the wheel (and the venv first, unless `deps` made it)
#   .ci/python.sh test     only the tests of the wheel `build` installed
# (.ci/run makes the venv beside the Rust build, builds the wheel after it (cargo holds the build
# directory's lock while it runs tests, so the wheel cannot be built then), and runs these tests
# after the Rust tests, while the browser test and clippy run beside.)
set -euo pipefail
cd "$(dirname "$0")/.."
PHASE=${1:-all}
PY=${PYTHON:-python3}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}; chmod 700 "$XDG_RUNTIME_DIR"
WORK=$PWD/target/ci-python
VPY="$WORK/venv/bin/python"
DEPS_DONE="$WORK/deps-done"
if [ "$PHASE" = deps ] || [ "$PHASE" = all ] || { [ "$PHASE" = build ] && [ ! -f "$DEPS_DONE" ]; }; then
  rm -rf "$WORK"; mkdir -p "$WORK"
  # Debian's python3 makes venvs only with python3-venv (ensurepip) installed.
  if ! { command -v "$PY" >/dev/null && "$PY" -m venv "$WORK/venv" >/dev/null 2>&1; }; then
    command -v apt-get >/dev/null || { echo "python.sh: $PY cannot make a venv" >&2; exit 1; }
    apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
    rm -rf "$WORK/venv"
    "$PY" -m venv "$WORK/venv"
  fi
  "$VPY" -m pip install -q --upgrade pip
  "$VPY" -m pip install -q maturin numpy pytest mrcfile
  # Optional dependency: without it the colormap test is skipped, nothing else changes.
  "$VPY" -m pip install -q matplotlib || echo "python.sh: matplotlib did not install; the colormap test will be skipped"
  # Optional: Ray for the movie-on-a-cluster test (an 81 MB wheel: 18 s here on a quiet machine,
  # 70 s beside a cargo build).
  "$VPY" -m pip install -q ray || echo "python.sh: ray did not install; the Ray movie test will be skipped"
  touch "$DEPS_DONE"
fi
if [ "$PHASE" = all ] || [ "$PHASE" = build ]; then
  # The wheel (abi3, Python >= 3.9).
  (cd python && "$WORK/venv/bin/maturin" build --release -i "$VPY" --out "$WORK/wheels")
  "$VPY" -m pip install -q --force-reinstall --no-deps "$WORK"/wheels/vrt-*.whl
fi
if [ "$PHASE" = all ] || [ "$PHASE" = test ]; then
  [ -x "$VPY" ] || { echo "python.sh: no venv in $WORK (run '.ci/python.sh build' first)" >&2; exit 1; }
  # From the repository root, so that `import vrt` finds the installed wheel, not python/vrt/.
  "$VPY" -m pytest -q -rs python/tests
  # The benchmark script runs (a tiny configuration: a run, not a timing).
  "$VPY" python/bench_render.py --size 32 --width 64 --height 48 --frames 2 --warmup 1
fi
