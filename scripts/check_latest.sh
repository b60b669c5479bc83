#!/usr/bin/env bash
# Upgrades noticed, not suffered: a fresh venv with the newest versions pyproject.toml allows
# (no constraints.txt), the test suite, and a replay of a dozen committed grid winners, saying
# which still reproduce their stored fitness and success. Exit status 0 only if all of it holds.
# VENV=DIR keeps the venv there (default: a temporary folder); extra arguments go to pytest.
set -uo pipefail
cd "$(dirname "$0")/.."
venv=${VENV:-$(mktemp -d)/venv}
rm -rf "$venv"
python3 -m venv "$venv"
. "$venv/bin/activate"
pip install -q --upgrade pip
pip install -q -e ".[test]" || exit 1
echo "== newest allowed versions, against the lock (constraints.txt):"
pip freeze --exclude-editable | sed -E 's/\+cpu$//' | sort > "$venv/../now.txt"
grep -v '^#' constraints.txt | sort | diff - "$venv/../now.txt" | grep '^[<>]' || echo "   the same"
echo "== the test suite"
python -m pytest -q "$@"
tests=$?
echo "== replays of committed grid winners"
python scripts/replay_check.py docs/experiment/results --seeds 0,1
replays=$?
echo "== tests: $([ $tests = 0 ] && echo pass || echo FAIL); replays: $([ $replays = 0 ] && echo all reproduce || echo 'NOT ALL reproduce')"
[ $tests = 0 ] && [ $replays = 0 ]
