#!/usr/bin/env bash
# Every test: installs the system packages if needed, then runs the whole suite (release
# build: the model tests integrate weeks of simulated time).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/system-deps.sh
exec cargo test --release --locked "$@"
