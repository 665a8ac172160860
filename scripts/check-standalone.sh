#!/usr/bin/env bash
# The repository must stand alone: a user's clone has nothing beside it. Fails when a tracked file
# refers to the development machine's shared folder (the one beside the clone, or an absolute /work
# path), so no
# test, benchmark, manifest or example can quietly read data from outside the clone.
set -euo pipefail
cd "$(dirname "$0")/.."
self=scripts/check-standalone.sh
# Spelled in pieces so that this file itself does not hold the paths it looks for.
dots='\.\.'
pattern="($dots/shared|/work/shared|/work/main)"
if hits=$(git grep -nE "$pattern" -- . ":(exclude)$self"); then
  echo "check-standalone: these tracked files refer to files outside the repository:" >&2
  echo "$hits" >&2
  exit 1
fi
echo "check-standalone: no tracked file refers to the shared folder beside the clone"
