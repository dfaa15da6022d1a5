#!/usr/bin/env bash
# Set up the environment if needed and run the test suite.
#   scripts/test.sh            the default suite (fast; what CI runs)
#   scripts/test.sh --slow     also the slow physics studies (pytest -m slow)
#   other arguments go to pytest
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/venv.sh" test
cd "$root"
marker=(-m "not slow")
args=()
for a in "$@"; do
  if [ "$a" = "--slow" ]; then marker=(); else args+=("$a"); fi
done
exec "$root/.venv/bin/python" -m pytest "${marker[@]}" "${args[@]}"
