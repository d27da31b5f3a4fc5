#!/usr/bin/env bash
# Run a crate's test binaries under valgrind memcheck; any memory error fails.
# Usage: scripts/valgrind-tests.sh CRATE...
set -euo pipefail
command -v valgrind >/dev/null || { apt-get update && apt-get install -y valgrind; }
for crate in "${@:-ipopt}"; do
bins=$(cargo test -p "$crate" --release --no-run --message-format=json 2>/dev/null \
  | python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["profile"]["test"]:
        print(m["executable"])')
for b in $bins; do
  echo "valgrind: $b"
  # One test thread: valgrind serialises threads anyway, and the output stays readable.
  # Fair scheduling: with valgrind's default lock a thread waking from a
  # timed wait can starve behind a busy one, and the tests that stop a
  # worker from a polling thread (ipopt-kkt's analysis) then see the
  # worker finish first.
  valgrind --quiet --fair-sched=yes --error-exitcode=99 --leak-check=no "$b" --test-threads=1 -q
done
echo "valgrind: no memory errors in $crate's tests"
done
