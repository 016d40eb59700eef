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
# The pinned wheels (pin, coal, pytracik) exist for CPython 3.11: prefer it when installed.
PYTHON="$(command -v python3.11 || command -v python3 || true)"
if [ -z "$PYTHON" ] && [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y python3 python3-venv
    PYTHON="$(command -v python3)"
fi
if [ -z "$PYTHON" ]; then
    echo "no python3 found" >&2
    exit 1
fi
echo "python: $PYTHON ($("$PYTHON" --version))"
if [ ! -x "$VENV/bin/python" ]; then
    if ! "$PYTHON" -m venv "$VENV"; then
        if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
            echo "$PYTHON -m venv failed; installing python3-venv"
            rm -rf "$VENV"
            apt-get update
            DEBIAN_FRONTEND=noninteractive apt-get install -y python3-venv
            "$PYTHON" -m venv "$VENV"
        else
            echo "$PYTHON -m venv failed (install python3-venv)" >&2
            exit 1
        fi
    fi
fi
"$VENV/bin/python" -m pip install --quiet -r tests/requirements.txt
"$VENV/bin/python" -m pip install --quiet -e clients

section "cargo test --workspace"
cargo test --workspace

section "pytest tests/"
export CLEARWAYD_BIN="${CLEARWAYD_BIN:-$CARGO_TARGET_DIR/debug/clearwayd}"
echo "daemon binary: $CLEARWAYD_BIN"
"$VENV/bin/python" -m pytest tests/ -v -rf

section "all tests passed"
