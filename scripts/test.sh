#!/usr/bin/env bash
# The whole test suite: the Rust crate (`cargo test`, GPU tests on any
# Vulkan adapter, llvmpipe included) and the Python package (pytest), the
# latter in the .venv that scripts/setup-python.sh sets up (run here first).
#
#   ./scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# a private runtime dir silences a harmless Vulkan loader warning
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/hillbatch-xdg-$(id -u)"
  mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi

# the GPU tests need a Vulkan adapter: on a machine without one, Mesa's
# software driver (llvmpipe); installed here when we may (root with apt-get)
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 \
   && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "== installing Mesa's software Vulkan driver (mesa-vulkan-drivers libvulkan1)"
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    mesa-vulkan-drivers libvulkan1 >/dev/null
fi

# the GPU legs' tally (tests/all/common.rs record_gpu_leg): emptied here,
# counted after cargo test; in CI (CI=true) a skipped leg fails the run
TALLY="${CARGO_TARGET_DIR:-target}/tmp/gpu_legs.txt"
mkdir -p "$(dirname "$TALLY")" && : > "$TALLY"

echo "== cargo test"
cargo test

RUN=$(grep -c '^run ' "$TALLY" || true)
SKIPPED=$(grep -c '^skipped ' "$TALLY" || true)
echo "== GPU legs: $RUN run, $SKIPPED skipped (tally: $TALLY)"
if [ "$SKIPPED" != 0 ]; then
  grep '^skipped ' "$TALLY" | sed 's/^/   /'
  case "${CI:-}" in
    1|true|yes) echo "== CI: a GPU leg skipped; failing"; exit 1 ;;
  esac
fi

echo "== Python package"
./scripts/setup-python.sh
# shellcheck disable=SC1091
source "${HILLBATCH_VENV:-.venv}/bin/activate"
echo "== pytest (in CI, CI=true: a skipped test fails the run; the count is printed at the end)"
HILLBATCH_CLI="$PWD/target/debug/hillbatch" python -m pytest python/tests -q "$@"
