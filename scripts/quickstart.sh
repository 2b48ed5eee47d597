#!/usr/bin/env bash
# The main job: installs the system packages if needed, builds, and runs the default case.
# Extra arguments go to space-elevator (e.g. `bash scripts/quickstart.sh design --json`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/system-deps.sh
exec cargo run --release --locked --quiet -- "$@"
