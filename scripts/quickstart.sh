#!/usr/bin/env bash
# The main job: installs the system packages if needed, builds, and runs the default case:
# the thesis's Fig. 4.2 transit on the rigid ribbon, with its outputs in out/thesis-fig4-2/.
# Arguments, if given, go to space-elevator instead (e.g. `bash scripts/quickstart.sh design`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/system-deps.sh
if [ "$#" -eq 0 ]; then
  set -- run scenarios/thesis-fig4-2.toml --out out/thesis-fig4-2
fi
exec cargo run --release --locked --quiet -- "$@"
