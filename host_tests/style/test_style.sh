#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# test_style.sh format|spdx ROOT — the tree passes the style tool, and the
# tool fails on a file that breaks its rule (so a pass means something).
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
  "$root/tools/format-check" || fail "the tree is not clang-formatted (tools/format-check --fix)"
  ;;
spdx)
  git -C "$tmp" init -q && printf 'int f(void);\n' > "$tmp/a.h" && git -C "$tmp" add a.h || exit 1
  "$root/tools/spdx" --root "$tmp" >/dev/null && fail "spdx passed a header without a licence line"
  "$root/tools/spdx" --root "$root" || fail "a source file has no SPDX line (tools/spdx --fix)"
  ;;
*) echo "usage: test_style.sh format|spdx ROOT" >&2; exit 2;;
esac
echo "test_style: $what ok"
