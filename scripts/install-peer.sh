#!/usr/bin/env bash
# Install the peer simulators used by froth's benchmarks: SPlisHSPlasH (PyPI package
# `pysplishsplash`, froth.bench_peer) and LAMMPS (PyPI package `lammps[mpi]`,
# froth.bench_lammps, the DEM peer of the bubble contacts).
#
# Usage: bash scripts/install-peer.sh [VENV]      (default: <repo>/.venv)
#
# Idempotent: system packages and the pip package are only installed when missing.
#
# Why the system packages: the pysplishsplash wheel bundles its own libGLdispatch but
# links the system libGL; without libgl1/libglvnd0/libx11-6 (and LD_PRELOAD of the
# system libGLdispatch.so.0, which froth.bench_peer sets for its child process),
# `import pysplishsplash` segfaults in __glDispatchInit.
#
# Why `lammps[mpi]`: the lammps wheel's liblammps.so links libmpi.so.12, which only the
# `mpich` wheel (the [mpi] extra) provides, in <venv>/lib; plain `lammps` does not load.
# froth.bench_lammps preloads that library itself, so no LD_LIBRARY_PATH is needed.
set -euo pipefail

PEER_VERSION="2.19.0"
LAMMPS_VERSION="2025.7.22.4.0"
REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${1:-$REPO_ROOT/.venv}"
APT_PKGS=(libgl1 libglvnd0 libx11-6)

log() { printf '[install-peer] %s\n' "$*"; }

# --- system libraries -------------------------------------------------------
missing=()
for p in "${APT_PKGS[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if ((${#missing[@]})); then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
            log "need root to apt-get install: ${missing[*]}" >&2; exit 1
        fi
    fi
    export DEBIAN_FRONTEND=noninteractive
    log "apt-get install ${missing[*]}"
    if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
        # Package lists absent or stale: refresh once and retry.
        log "apt-get update (package lists missing or stale)"
        $SUDO apt-get update
        $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
    fi
else
    log "system libraries present: ${APT_PKGS[*]}"
fi

# --- python package ---------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
    log "creating venv $VENV"
    python3 -m venv "$VENV"
fi
PY="$VENV/bin/python"

# pin SPEC DIST VERSION [NEEDS]: pip-install SPEC==VERSION unless distribution DIST is at
# VERSION already (and every distribution in NEEDS is present).
pin() {
    local spec="$1" dist="$2" want="$3" needs="${4:-}" have
    have="$("$PY" -c "
from importlib.metadata import version
for d in '$needs'.split():
    version(d)
print(version('$dist'))" 2>/dev/null || true)"
    if [ "$have" = "$want" ]; then
        log "$spec $want already installed in $VENV"
    else
        log "pip install $spec==$want into $VENV (had: ${have:-none})"
        "$PY" -m pip install --disable-pip-version-check "$spec==$want"
    fi
}
pin pysplishsplash pysplishsplash "$PEER_VERSION"
# lammps needs the [mpi] extra (mpich): without it liblammps.so cannot load.
pin "lammps[mpi]" lammps "$LAMMPS_VERSION" mpich
if ! "$PY" -c "import numpy" >/dev/null 2>&1; then
    "$PY" -m pip install --disable-pip-version-check numpy
fi

# --- smoke check (import only, with the LD_PRELOAD workaround) ----------------
GLD="$("$PY" - <<'EOF'
import glob
c = [p for d in ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib")
     for p in sorted(glob.glob(d + "/libGLdispatch.so.0*"))]
print(c[0] if c else "")
EOF
)"
if [ -z "$GLD" ]; then
    log "system libGLdispatch.so.0 not found" >&2; exit 1
fi
LD_PRELOAD="$GLD" "$PY" -c "import pysplishsplash, pysplishsplash.Exec" \
    && log "ok: pysplishsplash imports (LD_PRELOAD=$GLD)"
"$PY" - <<'EOF' && log "ok: lammps imports and has GRANULAR"
import ctypes, os, sys
lib = os.path.join(sys.prefix, "lib", "libmpi.so.12")
if os.path.isfile(lib):
    ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
import lammps
lmp = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
ok = lmp.has_package("GRANULAR")
lmp.close()
sys.exit(0 if ok else "lammps lacks the GRANULAR package")
EOF
