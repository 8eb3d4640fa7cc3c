#!/usr/bin/env bash
# The C++ style check of scripts/test: every tracked C++ file as clang-format (.clang-format, ROS
# style: Google base, 120 columns, braces on their own lines) would write it. Prints the files that
# differ and the first lines clang-format would change; exits 1 if any does.
#   scripts/lib/check_format.sh          check
#   scripts/lib/check_format.sh --fix    rewrite the files in place
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp' 2>/dev/null || find src include bench test python octomap_msgs -name '*.cpp' -o -name '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i --style=file "${files[@]}"
  exit $?
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f"
    clang-format --style=file --dry-run "$f" 2>&1 | head -n 6
    bad=1
  fi
done
[ $bad -eq 0 ] && echo "${#files[@]} C++ files formatted as .clang-format says"
exit $bad
