#!/usr/bin/env bash
# Builds the Rust engine into the froth package in .venv (release mode; `maturin develop`, or
# $MATURIN). scripts/setup.sh calls it last.
#
# The engine library goes in as a new file: maturin writes over the old one in place (the same
# inode), under any froth still running from this checkout, which has it mapped and would crash
# when its pages change. Moved aside first, the old file lives on for those processes; it is
# put back if the build fails. (tests/test_setup.py)
set -euo pipefail
cd "$(dirname "$0")/.."
SO=python/froth/_froth.abi3.so
[ ! -f "$SO" ] || mv -f "$SO" "$SO.in-use"
trap 'if [ -f "$SO" ]; then rm -f "$SO.in-use"; elif [ -f "$SO.in-use" ]; then mv -f "$SO.in-use" "$SO"; fi' EXIT
VIRTUAL_ENV="$PWD/.venv" PATH="$PWD/.venv/bin:$PATH" ${MATURIN:-maturin} develop --release --quiet 2>&1 | { grep -v '^$' || true; } | tail -n 3
