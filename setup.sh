#!/usr/bin/env bash
# Set up bvverify on a fresh Debian machine (root, Python 3.11): system packages, a virtual
# environment in .venv, and the project with its test tools.  Safe to run again.
set -euo pipefail
cd "$(dirname "$0")"
need_apt=()
command -v dot >/dev/null 2>&1 || need_apt+=(graphviz)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_apt+=(python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}" >/dev/null
  else
    echo "setup.sh: please install: ${need_apt[*]} (needs root)" >&2; exit 1
  fi
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip >/dev/null
.venv/bin/python -m pip install -q -e '.[test]'
# an editable install leaves the package uncompiled; compile it once so that every start-up
# (and PYTHONDONTWRITEBYTECODE environments) loads bytecode instead of re-parsing the sources
.venv/bin/python -m compileall -q verifier >/dev/null
