#!/usr/bin/env bash
# The system packages seacabin needs, checked before `make setup` builds the venv:
#   Python 3.11 with venv (bpy 5.0.1 is built for it), EGL + Mesa (headless OpenGL, llvmpipe
#   on the CPU), Xvfb (the viewer-window test), Node.js + npm (the Khronos glTF-Validator).
# What is missing is installed with apt-get when this can (root, or sudo without a password);
# otherwise it stops with the one command to run. Exit 0: everything is there.
#
# Each probe can be pointed elsewhere (the tests hide a library or a command this way):
#   PYTHON                   the Python to check (default python3.11)
#   SEACABIN_CHECK_LIBS      "soname=debian-package ..." loaded with dlopen
#   SEACABIN_CHECK_DRI       Mesa's software driver, a glob of files (one must exist)
#   SEACABIN_CHECK_COMMANDS  "command=debian-package ..." looked up on PATH
#   SEACABIN_SYSTEM_INSTALL  0: never install, only say what to run
#   SEACABIN_APT_GET         the apt-get to run (default apt-get)
set -uo pipefail

PYTHON=${PYTHON:-python3.11}
LIBS=${SEACABIN_CHECK_LIBS:-"libEGL.so.1=libegl1 libEGL_mesa.so.0=libegl-mesa0 libGL.so.1=libgl1 libGLX_mesa.so.0=libglx-mesa0"}
DRI=${SEACABIN_CHECK_DRI:-"/usr/lib/*/dri/swrast_dri.so /usr/lib*/dri/swrast_dri.so"}
COMMANDS=${SEACABIN_CHECK_COMMANDS:-"Xvfb=xvfb xauth=xauth node=nodejs npm=npm"}
APT_GET=${SEACABIN_APT_GET:-apt-get}

missing_packages() {
    local missing=() entry name package
    if ! command -v "$PYTHON" >/dev/null 2>&1; then
        missing+=(python3.11 python3.11-venv)
    elif ! "$PYTHON" -c "import ensurepip, venv" >/dev/null 2>&1; then
        missing+=(python3.11-venv)
    fi
    # dlopen through any Python there is: the libraries are what the viewer's GL loader opens.
    local probe=python3
    command -v "$PYTHON" >/dev/null 2>&1 && probe=$PYTHON
    local names=() unloadable
    for entry in $LIBS; do
        names+=("${entry%%=*}")
    done
    unloadable=$("$probe" - "${names[@]}" 2>/dev/null <<'PY'
import ctypes, sys
for name in sys.argv[1:]:
    try:
        ctypes.CDLL(name)
    except OSError:
        print(name)
PY
) || unloadable="${names[*]}"  # no Python at all: none can be checked
    for entry in $LIBS; do
        name=${entry%%=*} package=${entry#*=}
        if printf '%s\n' $unloadable | grep -qxF "$name"; then
            missing+=("$package")
        fi
    done
    local driver found=0
    # shellcheck disable=SC2086  # the globs are meant to expand
    for driver in $DRI; do
        [ -e "$driver" ] && found=1
    done
    [ "$found" = 1 ] || missing+=(libgl1-mesa-dri)
    for entry in $COMMANDS; do
        name=${entry%%=*} package=${entry#*=}
        command -v "$name" >/dev/null 2>&1 || missing+=("$package")
    done
    printf '%s\n' "${missing[@]}" | awk 'NF && !seen[$0]++' | tr '\n' ' '
}

missing=$(missing_packages)
if [ -z "$missing" ]; then
    echo "system: Python 3.11, EGL/Mesa, Xvfb, Node.js: all present"
    exit 0
fi

sudo=""
can_install=0
if [ "${SEACABIN_SYSTEM_INSTALL:-1}" != 0 ] && command -v "$APT_GET" >/dev/null 2>&1; then
    if [ "$(id -u)" -eq 0 ]; then
        can_install=1
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        can_install=1 sudo="sudo"
    fi
fi
command_line="sudo apt-get install -y $missing"
if [ "$can_install" != 1 ]; then
    echo "system: missing ${missing% }; run: ${command_line% }" >&2
    exit 1
fi

echo "system: installing ${missing% }"
# shellcheck disable=SC2086  # one word per package
if ! { DEBIAN_FRONTEND=noninteractive $sudo "$APT_GET" update -qq &&
    DEBIAN_FRONTEND=noninteractive $sudo "$APT_GET" install -y -qq $missing; }; then
    echo "system: apt-get could not install ${missing% }; run: ${command_line% }" >&2
    exit 1
fi
still=$(missing_packages)
if [ -n "$still" ]; then
    # python3.11 is not in every release (Ubuntu 24.04: the deadsnakes PPA has it).
    echo "system: still missing ${still% } after apt-get; install it by hand" >&2
    exit 1
fi
echo "system: installed ${missing% }"
