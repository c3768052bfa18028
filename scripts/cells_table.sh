#!/bin/sh
# One CSV row per finished lce-fem run of a unit cell: its size, mesh, energy, amplitude, shape
# (power of the second wave over the first: a cross-hatch has both, a stripe one) and the surface
# curvature, nodal and at the pattern's scale (lce-frames on its checkpoint).
# Usage: scripts/cells_table.sh OUT_PREFIX...   (each with OUT.scene, OUT.ckpt, OUT_summary.txt)
# Needs bin/lce-frames (make).
set -e
B=$(dirname "$0")/../bin
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
echo "run,Lx_over_t,Ly_over_t,nx,ny,nz,energy_density,amplitude_over_t,power2_over_power1,shape,stop,kappa_nodal_t,kappa_t2_t,kappa_t4_t,kappa_t8_t"
for p in "$@"; do
  s="${p}_summary.txt"
  [ -f "$s" ] || { echo "cells_table: $s: no summary" >&2; exit 1; }
  "$B/lce-frames" -o "$T/f" "$p.scene" "$p.ckpt" > /dev/null
  stop=$(awk '/^stage/ {print $NF}' "$s" | tail -1)
  awk -v run="$(basename "$p")" -v stop="$stop" -F'[ ,]+' '
    /^mesh:/ { Lx = $2; Ly = $4; t = $6; nx = $7; ny = $9; nz = $11 }
    /^energy per reference volume:/ { E = $5 }
    END { printf "%s,%.6f,%.6f,%d,%d,%d,%s,", run, Lx / t, Ly / t, nx, ny, nz, E }' "$s"
  tail -1 "$T/f_waves.csv" | awk -F, -v stop="$stop" '{ r = $10 > 0 ? $15 / $10 : 0;
    printf "%s,%.4f,%s,%s,%s,%s,%s,%s\n", $4, r, (r > 0.3 ? "cross-hatch" : "stripe"), stop, $18, $19, $20, $21 }'
  rm -f "$T"/f_*
done
