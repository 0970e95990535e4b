#!/usr/bin/env bash
# Regenerate the closed-loop MSS reference missions in this folder with GNU Octave and MSS.
#   MSS=/path/to/MSS ./make_reference.sh        (MSS: a checkout of github.com/cybergalactic/MSS)
# The CSVs here were made from MSS commit 736a3d1 with Octave 7.3 (Debian: apt-get install octave).
# Each ref_*.m runs a SIM script's closed loop line for line, calling MSS's own functions, with the
# script's noise and random walks removed; see README.md.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
: "${MSS:?set MSS to a checkout of the MSS toolbox}"
T_FINAL="${T_FINAL:-900}"                          # seconds simulated
VESSELS="${VESSELS:-otter remus100 npsauv mariner}"  # a subset to redo only those (about 4 min each)
log="${TMPDIR:-/tmp}/mss_closed_loop_reference.log"
calls=""
for v in $VESSELS; do calls="$calls ref_$v('$here', $T_FINAL);"; done
octave-cli --no-gui --quiet --eval "addpath(genpath('$MSS')); addpath('$here'); more off; $calls" \
  > "$log" 2>&1 || { tail -20 "$log"; exit 1; }
echo "wrote $(ls "$here"/*.csv | wc -l) CSV files to $here"
