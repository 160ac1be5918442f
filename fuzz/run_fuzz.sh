#!/usr/bin/env bash
# One libFuzzer run of a tandem fuzz target (fuzz/README.md):
#   run_fuzz.sh TARGET SECONDS SEED_DIR WORK_DIR      (the environment's TANDEM_FUZZ_SECONDS overrides SECONDS)
# Starts from SEED_DIR (read only) into a fresh WORK_DIR/corpus, stops after SECONDS, keeps any
# crashing input in WORK_DIR/artifacts and prints one summary line: executions, corpus, crashes.
# Exit status: 0 when the run found nothing, 1 on a finding (a crash, a sanitizer report, an
# exception that escaped, an error message without the file name, an out-of-memory or a timeout).
set -uo pipefail
target=$1 seconds=${TANDEM_FUZZ_SECONDS:-$2} seeds=$3 work=$4  # TANDEM_FUZZ_SECONDS: make fuzz
name=$(basename "$target")
rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts" "$work/tmp"
# 2 GiB of RSS and 10 s per input: an allocation from a corrupt count or a runaway loop is a finding
TMPDIR="$work/tmp" "$target" -max_total_time="$seconds" -seed=1 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" "$seeds" >"$work/log.txt" 2>&1
rc=$?
execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log.txt" | grep -o '[0-9]*$' | tail -1)
corpus=$(ls "$work/corpus" | wc -l)
crashes=$(ls "$work/artifacts" | wc -l)
echo "$name: ${execs:-0} executions in ${seconds} s, corpus ${corpus} inputs (from $(ls "$seeds" | wc -l) seeds), ${crashes} findings"
if [ $rc -ne 0 ] || [ "$crashes" -ne 0 ]; then
  tail -n 60 "$work/log.txt"
  exit 1
fi
exit 0
