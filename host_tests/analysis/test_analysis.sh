#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# test_analysis.sh planted|tree ROOT
#   planted: tools/analyse, given only a file with planted defects, exits 1
#            and names each defect as file:line: rule (a cppcheck check, a
#            MISRA rule that no deviation covers, a clang-tidy check), while a
#            construct that a rule-wide deviation covers (D01: two returns)
#            is not reported; a clean file passes; a malformed deviation list
#            fails naming file:line; bad usage is exit 2.
#   tree:    tools/analyse on the firmware paths exits 0.
set -uo pipefail
what=$1 root=$2
fail() { echo "test_analysis: FAIL: $*"; exit 1; }
case $what in
planted)
  tmp=$(mktemp -d) || exit 1
  trap 'rm -rf "$tmp"' EXIT
  # line numbers matter: the expectations below name them
  cat > "$tmp/planted.c" <<'C'
/* SPDX-License-Identifier: Apache-2.0 */
#include <stdint.h>
int planted_uninit(int c);
int planted_uninit(int c)
{
    int x;
    if (c > 0) return 1;
    return x;
}
uint64_t planted_suffix(void);
uint64_t planted_suffix(void)
{
    return 1ull << 40;
}
int planted_div(int a);
int planted_div(int a)
{
    int z = 0;
    return a / z;
}
C
  out=$("$root/tools/analyse" --files '^$' --plant "$tmp/planted.c" 2>&1); rc=$?
  echo "$out"
  [ "$rc" = 1 ] || fail "exit $rc on planted defects (want 1)"
  p=$(realpath "$tmp/planted.c")
  for want in "$p:8: uninitvar:" "$p:13: misra-c2012-7.3:" "$p:19: clang-analyzer-core.DivideZero:"; do
    grep -qF -- "$want" <<<"$out" || fail "not reported: $want"
  done
  grep -q -- "misra-c2012-15.5" <<<"$out" && fail "the D01 deviation (15.5, rule-wide) was not applied"
  # every finding is one line "file:line: rule: message"
  grep -F -- "$p:" <<<"$out" | grep -vqE '^[^:]+:[0-9]+: [A-Za-z0-9_.-]+: .+' && fail "a finding line is not file:line: rule: message"
  # a clean file passes (the tool does not fail on everything)
  printf '/* SPDX-License-Identifier: Apache-2.0 */\nint planted_ok(int a);\nint planted_ok(int a)\n{\n    return a + 1;\n}\n' > "$tmp/clean.c"
  "$root/tools/analyse" --files '^$' --plant "$tmp/clean.c" >"$tmp/clean.out" 2>&1 || { cat "$tmp/clean.out"; fail "a clean file was refused"; }
  # a malformed deviation list fails, naming file:line
  printf '# list\n\n### D01 misra-c2012-15.5 - no findings count, no reason\n- scope: `*`\n' > "$tmp/bad.md"
  out=$("$root/tools/analyse" --files '^$' --plant "$tmp/clean.c" --deviations "$tmp/bad.md" 2>&1); rc=$?
  [ "$rc" = 1 ] || fail "exit $rc on a malformed deviation list (want 1)"
  grep -qF -- "$(realpath "$tmp/bad.md"):3: D01 has no justification" <<<"$out" || fail "the malformed list is not named file:line ($out)"
  # bad usage is refused with exit 2
  "$root/tools/analyse" --plant "$tmp/none.c" >/dev/null 2>&1; [ $? = 2 ] || fail "a missing --plant file is not exit 2"
  "$root/tools/analyse" --files '(' >/dev/null 2>&1; [ $? = 2 ] || fail "a bad --files regex is not exit 2"
  ;;
tree)
  "$root/tools/analyse" || fail "unjustified findings (see above; firmware/MISRA-DEVIATIONS.md, .clang-tidy)"
  ;;
*) echo "usage: test_analysis.sh planted|tree ROOT" >&2; exit 2;;
esac
echo "test_analysis: $what ok"
