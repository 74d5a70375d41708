#!/usr/bin/env bash
# Checks the repository's style: clang-format (.clang-format) on every C++ file of native/ and
# tests/, ruff (pyproject.toml) on every Python file. Run by scripts/test.sh; `--fix` applies
# both formatters and ruff's safe fixes instead of checking.
set -euo pipefail
cd "$(dirname "$0")/.."
RUFF="${ATOLL_RUFF:-.venv/bin/ruff}"
mapfile -t cxx < <(git ls-files -co --exclude-standard 'native/*.cpp' 'native/*.h' 'native/*.cpp.in' 'tests/*.cpp' 'tests/*.h' | grep -v '\.in$' | while read -r f; do [ -f "$f" ] && echo "$f"; done)
python_dirs=(python addon tests scripts)
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${cxx[@]}"
  "$RUFF" check --fix --quiet "${python_dirs[@]}" || true
  "$RUFF" format --quiet "${python_dirs[@]}"
  exit 0
fi
status=0
clang-format --dry-run --Werror "${cxx[@]}" || { echo "lint: C++ files are not formatted (bash scripts/lint.sh --fix)"; status=1; }
"$RUFF" check --quiet "${python_dirs[@]}" || { echo "lint: ruff found problems"; status=1; }
"$RUFF" format --check --quiet "${python_dirs[@]}" || { echo "lint: Python files are not formatted (bash scripts/lint.sh --fix)"; status=1; }
[ $status -eq 0 ] && echo "lint: ${#cxx[@]} C++ files and the Python of ${python_dirs[*]} are clean"
exit $status
