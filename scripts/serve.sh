#!/usr/bin/env bash
# Set up the environment if needed and start the service: the API with local worker
# processes, SQLite under ./data. Extra arguments go to `woundsim serve`
# (e.g. --port 8080 --workers 2).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/venv.sh"
cd "$root"
exec "$root/.venv/bin/woundsim" serve --data-dir "$root/data" "$@"
