#!/usr/bin/env bash
# Runs every command shown in the fenced code blocks of README.md and docs/*.md that can run offline
# on the bundled data, so the documentation stays true: a line starting with "./build/tandem" (lines
# ending in "\" continue it) is run as written, from a scratch folder that has the repository's
# params/ and data/ and ./build/tandem, one folder per document (so a document's commands may build on
# each other, e.g. replays then a report). Other lines (output shown, synopses such as "tandem run
# --params FILE ...", make/cmake) are not commands. Commands that cannot run here are skipped by the
# explicit list below, each with its reason; every skip is printed.
#
# usage: run_doc_commands.sh SOURCE_DIR BUILD_DIR      (ctest: docs.commands_run, part of make test)
set -u
src=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
[ -x "$build/tandem" ] || { echo "no $build/tandem"; exit 1; }

# Skipped commands: a pattern (extended regex, matched against the whole command) and its reason.
skip_pat=(
  '\.\./shared|/path/to/|\$S([^A-Za-z_]|$)|\$\{S\}|\$SCHREIBER|\$MOISSENET|moissenet2019|lauflabor|opensim_subject01|manifest_shared_all|--manifest-base'
  '(^| )(FILE|DIR|TRIAL|RUN_DIR|LOG|CSV)( |$|\.)|<[a-z]|\.\.\.'
  '--iface (vcan|can)[0-9]'
  '(^| )run .*--duration [0-9]'
  '(^| )bench/'
)
skip_why=(
  'needs a data set tandem does not ship (the doc says where to get it)'
  'a template with placeholders, not a command'
  'needs a CAN interface (hardware or a vcan device)'
  'runs in real time for the given duration; the same code paths run in the test suite'
  'a benchmark: a long measurement on purpose, not a check of the docs'
)

# Commands whose documented outcome is a non-zero exit code: a pattern and the expected code.
expect_pat=(
  '--backend can .*--inject '
)
expect_rc=(
  5  # an injected CAN device fault: the supervisor latches, tandem run exits 5 (docs/can.md)
)

fail=0; ran=0; skipped=0
for doc in "$src/README.md" "$src"/docs/*.md; do
  name=${doc#"$src/"}
  work=$(mktemp -d)
  ln -s "$src/params" "$work/params"
  ln -s "$src/data" "$work/data"
  mkdir -p "$work/build"
  ln -s "$build/tandem" "$work/build/tandem"
  # fenced blocks -> one command per line (continuations joined)
  mapfile -t cmds < <(awk '
    /^[ \t]*```/ { inb = !inb; next }
    inb {
      line = $0; sub(/^[ \t]+/, "", line)
      if (cont != "") { cur = cur " " line } else { cur = line }
      if (cur ~ /\\$/) { sub(/\\$/, "", cur); cont = 1; next }
      cont = ""
      if (cur ~ /^\.\/build\/tandem( |$)/) print cur
    }' "$doc")
  for c in "${cmds[@]}"; do
    c=$(printf '%s' "$c" | sed -e 's/[[:space:]]*#.*$//' -e 's/[[:space:]]\+/ /g')
    reason=""
    for i in "${!skip_pat[@]}"; do
      [ "$i" -eq 3 ] && [[ $c == *--virtual-clock* ]] && continue  # a virtual clock runs as fast as it can
      if printf '%s' "$c" | grep -Eq -- "${skip_pat[$i]}"; then reason=${skip_why[$i]}; break; fi
    done
    if [ -n "$reason" ]; then
      echo "SKIP $name: $c"
      echo "     ($reason)"
      skipped=$((skipped + 1))
      continue
    fi
    ran=$((ran + 1))
    want=0
    for i in "${!expect_pat[@]}"; do
      if printf '%s' "$c" | grep -Eq -- "${expect_pat[$i]}"; then want=${expect_rc[$i]}; break; fi
    done
    out=$(cd "$work" && timeout 120 bash -c "$c" 2>&1)
    rc=$?
    if [ "$rc" -eq "$want" ]; then
      echo "ok   $name: $c"
    else
      echo "FAIL $name (exit $rc, expected $want): $c"
      printf '%s\n' "$out" | tail -n 5 | sed 's/^/     /'
      fail=$((fail + 1))
    fi
  done
  rm -rf "$work"
done
echo "doc commands: $ran run, $fail failed, $skipped skipped"
[ "$ran" -gt 0 ] || { echo "no command found: the extraction is broken"; exit 1; }
[ "$fail" -eq 0 ]
