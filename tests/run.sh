#!/usr/bin/env bash
# The test command: builds everything, prepares the Python environment, runs the Rust tests
# and the pytest suite (which starts the real daemon). Idempotent: a second run reuses .venv.
set -euo pipefail

cd "$(dirname "$0")/.."
REPO="$(pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$REPO/target}"
VENV="$REPO/.venv"

section() {
    printf '\n==== %s ====\n' "$*"
}

section "cargo build (debug, workspace, all targets)"
cargo build --workspace --all-targets

section "python environment ($VENV)"
if [ ! -x "$VENV/bin/python" ]; then
    if ! python3 -m venv "$VENV"; then
        if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
            echo "python3 -m venv failed; installing python3-venv"
            rm -rf "$VENV"
            apt-get update
            DEBIAN_FRONTEND=noninteractive apt-get install -y python3-venv
            python3 -m venv "$VENV"
        else
            echo "python3 -m venv failed (install python3-venv)" >&2
            exit 1
        fi
    fi
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet -r tests/requirements.txt
"$VENV/bin/python" -m pip install --quiet -e clients

section "cargo test --workspace"
cargo test --workspace

section "pytest tests/"
export CLEARWAYD_BIN="${CLEARWAYD_BIN:-$CARGO_TARGET_DIR/debug/clearwayd}"
echo "daemon binary: $CLEARWAYD_BIN"
"$VENV/bin/python" -m pytest tests/ -v -rf

section "all tests passed"
