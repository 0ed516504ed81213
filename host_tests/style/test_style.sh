#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# test_style.sh format|spdx|fnlen ROOT — the tree passes the style tool, and
# the tool fails on a file that breaks its rule (so a pass means something).
set -uo pipefail
what=$1 root=$2
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test_style: FAIL: $*"; exit 1; }
case $what in
format)
  printf 'int  f( int x ){return x+1;}\n' > "$tmp/bad.c"
  cp "$root/.clang-format" "$tmp/.clang-format"
  "$root/tools/format-check" "$tmp/bad.c" >/dev/null && fail "format-check passed an unformatted file"
  printf '#!/bin/sh\nexit  0\n' > "$tmp/script.sh" && cp "$tmp/script.sh" "$tmp/script.orig"
  "$root/tools/format-check" --fix "$tmp/script.sh" 2>/dev/null; [ $? = 2 ] || fail "format-check took a shell script"
  cmp -s "$tmp/script.sh" "$tmp/script.orig" || fail "format-check --fix rewrote a shell script"
  "$root/tools/format-check" || fail "the tree is not clang-formatted (tools/format-check --fix)"
  ;;
spdx)
  git -C "$tmp" init -q && printf 'int f(void);\n' > "$tmp/a.h" && git -C "$tmp" add a.h || exit 1
  "$root/tools/spdx" --root "$tmp" >/dev/null && fail "spdx passed a header without a licence line"
  "$root/tools/spdx" --root "$root" || fail "a source file has no SPDX line (tools/spdx --fix)"
  ;;
fnlen)
  # planted FILE LINES [COMMENT]: a function of LINES lines (signature to
  # closing brace) in $tmp/firmware/FILE, COMMENT right above it
  planted() {
    { echo "/* SPDX-License-Identifier: Apache-2.0 */"
      [ -n "${3:-}" ] && echo "$3"
      echo "int planted(int x)"; echo "{"
      for ((i = 0; i < $2 - 4; i++)); do echo "    x += $i;"; done
      echo "    return x;"; echo "}"; } > "$tmp/firmware/$1"
  }
  fnlen() { "$root/tools/fnlen" --root "$tmp" firmware > "$tmp/out" 2>&1; }
  mkdir "$tmp/firmware" || exit 1
  planted a.c 60 && fnlen || fail "fnlen refused a function of exactly 60 lines"
  grep -q "  60  firmware/a.c:2 planted\$" "$tmp/out" || fail "fnlen did not measure 60 lines: $(cat "$tmp/out")"
  planted a.c 61 && fnlen && fail "fnlen passed a 61-line function without a reason"
  grep -q "^firmware/a.c:2: planted is 61 lines (limit 60)" "$tmp/out" || fail "fnlen did not name file:line: $(cat "$tmp/out")"
  planted a.c 61 "/* Long function: one flat table of cases. */" && fnlen || fail "fnlen refused a justified function"
  grep -q "61  firmware/a.c:3 planted (justified)" "$tmp/out" || fail "fnlen did not list it as justified"
  planted a.c 61 "/* Long function: */" && fnlen && fail "fnlen took a \"Long function:\" with no reason"
  "$root/tools/fnlen" --root "$tmp" no_such_dir >/dev/null 2>&1; [ $? -eq 2 ] || fail "fnlen: a missing folder is not exit 2"
  "$root/tools/fnlen" --root "$root" --top 5 > "$tmp/out" 2>&1; rc=$?
  cat "$tmp/out"
  for d in fusion control firmware hal; do
    grep -q "^fnlen: longest in $d/: [0-9]* lines, $d/" "$tmp/out" || fail "no longest function printed for $d/"
  done
  [ $rc -eq 0 ] || fail "a function over 60 lines gives no \"Long function:\" reason (above)"
  ;;
*) echo "usage: test_style.sh format|spdx|fnlen ROOT" >&2; exit 2;;
esac
echo "test_style: $what ok"
