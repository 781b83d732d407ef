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

echo "== cargo test"
cargo test

echo "== Python package"
./scripts/setup-python.sh
# shellcheck disable=SC1091
source "${HILLBATCH_VENV:-.venv}/bin/activate"
echo "== pytest"
HILLBATCH_CLI="$PWD/target/debug/hillbatch" python -m pytest python/tests -q "$@"
