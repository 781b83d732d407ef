#!/usr/bin/env bash
# Sets up the Python side: a virtual environment .venv at the repository
# root (gitignored), the Python dependencies (numpy, scipy, pandas, pytest,
# jax, dask[distributed], matplotlib, SALib (the Sobol' reference), maturin), and the hillbatch package
# built from python/ into it (maturin develop).
#
#   ./scripts/setup-python.sh            # then: source .venv/bin/activate
#
# HILLBATCH_PY_PROFILE picks the Cargo profile of the extension: `dev`
# (default; the root Cargo.toml gives hillbatch and the binding opt-level 2,
# so it shares the dependencies `cargo test` built in target/debug, and a run
# after `cargo test` compiles only the library, without its `cli` feature,
# and the binding) or `release`.
set -euo pipefail
cd "$(dirname "$0")/.."

PY="${PYTHON:-python3}"
VENV="${HILLBATCH_VENV:-.venv}"
PROFILE="${HILLBATCH_PY_PROFILE:-dev}"

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup-python: creating $VENV with $("$PY" --version 2>&1)"
  "$PY" -m venv "$VENV"
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"
python -m pip install --quiet --disable-pip-version-check --upgrade pip
python -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.14,<2" numpy scipy pandas pytest jax "dask[distributed]" matplotlib "SALib==1.6.*"
echo "setup-python: building python/ (profile $PROFILE) into $VENV"
(cd python && maturin develop --profile "$PROFILE")
python -c "import hillbatch as hb; print('setup-python: hillbatch', hb.__version__, 'from', hb.__file__)"
