# Sourced by scripts/install and scripts/lock (not run on its own): which Python makes the project's virtual
# environments, how one is made, and how a missing Debian package is installed.

# The interpreter that creates .venv: STS_PYTHON if set, else the first python3 on PATH; 3.11 or newer.
PYTHON="${STS_PYTHON:-python3}"
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "error: $PYTHON not found: install Python 3.11+ (Debian: apt-get install python3) or set STS_PYTHON" >&2
  exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  echo "error: $PYTHON is Python $("$PYTHON" -c 'import platform; print(platform.python_version())');" \
    "the project needs 3.11+ (set STS_PYTHON to one)" >&2
  exit 1
fi

# apt_install PKG...: from Debian, as root or through sudo.
apt_install() {
  local sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo"
  $sudo apt-get update -qq && $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"
}

# make_venv DIR: a new, empty virtual environment at DIR (whatever was there is removed). Debian's own python3
# leaves venv's pip bootstrap (ensurepip) to the python3-venv package: installed here when it is missing.
make_venv() {
  local dir=$1
  rm -rf "$dir"
  if ! "$PYTHON" -m venv "$dir" >/dev/null 2>&1; then
    rm -rf "$dir"
    echo "== $PYTHON -m venv failed: installing Debian's python3-venv"
    apt_install python3-venv
    "$PYTHON" -m venv "$dir"
  fi
}

# The pip options every install and lock uses.
PIP_OPTS=(-q --disable-pip-version-check --no-input)
