#!/usr/bin/env bash
# The test suite (the README's test command; .ci/run runs it): the crate's tests, then the Python
# package built into a venv under target/ and its pytest suite. Fails when pytest fails or
# collects no tests.
set -euo pipefail
cd "$(dirname "$0")"

cargo test --release
# The CLI the Python tests compare with (cargo test has built it; this makes sure).
cargo build --release

venv=target/python-venv
# maturin (the build backend) runs from the venv.
export PATH="$PWD/$venv/bin:$PATH"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q maturin numpy pandas gymnasium pytest
# Built in release against the same system MuJoCo, in this target/ (the cargo workspace's).
"$venv/bin/python" -m pip install -q --no-build-isolation --force-reinstall --no-deps ./python

status=0
"$venv/bin/python" -m pytest -q -p no:cacheprovider --rootdir=python/tests python/tests || status=$?
if [ "$status" -eq 5 ]; then
  echo "pytest collected no tests (python/tests)" >&2
  exit 1
fi
exit "$status"
