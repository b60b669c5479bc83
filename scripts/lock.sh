#!/usr/bin/env bash
# Remake constraints.txt, the lock of every version the tests and committed results use
# (Python 3.11, Linux x86-64): a fresh venv, `pip install -e ".[test,docs]"` with the pins given as
# arguments (e.g. scripts/lock.sh mujoco==4.1.0; none: the newest pyproject.toml allows), then
# pip freeze. Run the tests against it before committing it.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$(mktemp -d)/venv
python3 -m venv "$venv"
. "$venv/bin/activate"
pip install -q --upgrade pip
pip install -q -e ".[test,docs]" "$@"
{
  sed -n '1,/^# README.*lock.sh\.$/p' constraints.txt
  pip freeze --exclude-editable | sed -E 's/^(torch==[0-9.]+)\+cpu$/\1/'
} > constraints.txt.new
mv constraints.txt.new constraints.txt
echo "wrote constraints.txt ($(grep -vc '^#' constraints.txt) packages; $(grep '^mujoco==' constraints.txt))"
