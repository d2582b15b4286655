#!/usr/bin/env bash
# Tests of the Python package: builds it with `pip install ./python` (maturin from PyPI) into a
# fresh virtual environment, with pytest, numpy, pandas and dask[distributed], and runs
# python/tests. Exits non-zero on any failure, and when pytest collected no test (exit 5).
#
# Environment: PYTHON (default python3, >= 3.11); CARGO_TARGET_DIR (default <repo>/target: the
# third-party crates the CLI build compiled there are reused); GAITLAB_VENV (default
# $CARGO_TARGET_DIR/python-ci-venv, recreated); GAITLAB_BIN (default the CLI in the target
# dir, built with --no-default-features if missing; the tests compare the API with it).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
python=${PYTHON:-python3}
venv=${GAITLAB_VENV:-$CARGO_TARGET_DIR/python-ci-venv}
start=$SECONDS

"$python" -c 'import sys; assert sys.version_info >= (3, 11), sys.version' ||
    { echo "python/ci.sh: needs Python >= 3.11 ($python)" >&2; exit 1; }

export GAITLAB_BIN=${GAITLAB_BIN:-$CARGO_TARGET_DIR/release/gaitlab}
if [[ ! -x $GAITLAB_BIN ]]; then
    (cd "$root" && cargo build --release --no-default-features)
fi

rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    pytest numpy pandas "dask[distributed]"
echo "python/ci.sh: test dependencies installed ($((SECONDS - start)) s)"
"$venv/bin/python" -m pip install --disable-pip-version-check --quiet "$here"
echo "python/ci.sh: gaitlab built and installed ($((SECONDS - start)) s)"

export GAITLAB_REQUIRE_CLI=1
rc=0
# From the tests' directory, so that `import gaitlab` is the installed package.
(cd "$here/tests" && "$venv/bin/python" -m pytest -p no:cacheprovider -q .) || rc=$?
echo "python/ci.sh: pytest exit code $rc after $((SECONDS - start)) s"
if ((rc == 5)); then
    echo "python/ci.sh: pytest collected no tests" >&2
    exit 1
fi
exit "$rc"
