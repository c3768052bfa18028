#!/bin/sh
# The unit-cell search for every cell of the Supplement's Table S1 (#1-#6), one lce-cell search each.
#   usage: scripts/cells_all.sh (--plan | --run | --collect) [more lce-cell options, e.g. -j 2 --fine2 1.25]
# Each cell's base is scenes/r2_cell_base.scene (or $BASE) with its table tables/r2_ls<ls>_a<a>.lcet
# (make tables; the default (2, 0.05) falls back to data/), written to out/cells/ls<ls>_a<a>_base.scene.
# The estimate (a1, a2) and the first f of the cooling ramp are those of results/cells.csv's runs:
# (1.25 Lx, Ly) of Table S1 for #1, #2, #4-#6 with f from 0.96; for #3 (1.8 t, 3.12 t), where a scan
# of a1 at a2 = 3.12 t put the minimum (Table S1's (1.50, 3.12) t window falls towards larger a1),
# with f from 0.9. Windows of step 0.2 t (override: --step). Rows go to results/cells.csv (or
# $CELLS_CSV). Cells whose table is missing are skipped with a note.
set -eu
[ $# -ge 1 ] || { sed -n '2,10p' "$0"; exit 2; }
mode=$1; shift
case $mode in --plan|--run|--collect) ;; *) echo "cells_all.sh: first argument: --plan, --run or --collect" >&2; exit 2;; esac
base=${BASE:-scenes/r2_cell_base.scene}
cell=${LCE_CELL:-bin/lce-cell}
csv=${CELLS_CSV:-results/cells.csv}
[ -r "$base" ] || { echo "cells_all.sh: cannot read $base" >&2; exit 1; }
mkdir -p out/cells
rc=0
while read -r n ls a lx ly f0; do
  table=tables/r2_ls${ls}_a${a}.lcet
  [ -f "$table" ] || [ "$ls,$a" != "2,0.05" ] || table=data/r2_ls2_a0.05.lcet
  if [ ! -f "$table" ]; then echo "cells_all.sh: cell #$n: no $table (make tables): skipped"; continue; fi
  b=out/cells/ls${ls}_a${a}_base.scene
  sed -e "s|^table = .*|table = $table|" -e "s|^ramp_from = .*|ramp_from = $f0|" "$base" > "$b"
  est="-a $lx -b $ly --step 0.2"
  echo "== cell #$n: lambda_s $ls, alpha $a ($est)"
  # shellcheck disable=SC2086
  "$cell" "$mode" $est --prefix "out/cells/ls${ls}_a${a}" --cells-csv "$csv" "$@" "$b" < /dev/null || { r=$?; echo "cells_all.sh: cell #$n: exit $r"; [ $r -eq 130 ] && exit 130; rc=$r; }
done <<'CELLS'
1 1.44 0.05 0.0912 0.157 0.96
2 1.71 0.05 0.0938 0.155 0.96
3 2 0.05 0.09 0.156 0.9
4 2.15 0.05 0.0875 0.15 0.96
5 2.15 0.15 0.0825 0.172 0.96
6 2.15 0.3 0.0688 0.162 0.96
CELLS
exit $rc
