#!/bin/sh
# The unit-cell searches of Table S1 on h = t/15 with the spacing held exactly and mesh sequencing.
#   usage: scripts/cells_t15.sh (--plan | --run | --collect) N [more lce-cell options, e.g. -j 2]
# N is the cell (1-6). The base is scenes/r2_cell_base.scene with the cell's table
# tables/r2_ls<ls>_a<a>.lcet (make tables TABLE_CELLS=<ls>,<a>; the default (2, 0.05) falls back
# to data/), h = t/15 (nx = 21 on Lx = 0.07, ny = 45 on Ly = 0.15, nz = 16), f cooled from 0.96,
# written to out/cells_t15/ls<ls>_a<a>_base.scene. The window: a step of two spacings (0.133 t),
# every cell first grown on 2/3 of its nodes per length and finished on its own mesh
# (--coarse 0.667), the optimum on the same mesh (--fine 1). The estimate is Table S1's cell,
# except #5, centred on the lowest cell (1.333, 3.4) t of a first window of one spacing
# (results/cells_ls2.15_a0.15_t15_window.csv). Rows are not merged into results/cells.csv
# (that holds the t/10 and t/20 searches); --cells-csv FILE does it.
set -eu
[ $# -ge 2 ] || { sed -n '2,12p' "$0"; exit 2; }
mode=$1; n=$2; shift 2
case $mode in --plan|--run|--collect) ;; *) echo "cells_t15.sh: first argument: --plan, --run or --collect" >&2; exit 2;; esac
base=${BASE:-scenes/r2_cell_base.scene}
cell=${LCE_CELL:-bin/lce-cell}
[ -r "$base" ] || { echo "cells_t15.sh: cannot read $base" >&2; exit 1; }
line=$(awk -v n="$n" '$1 == n' <<'CELLS'
1 1.44 0.05 0.073 0.157
2 1.71 0.05 0.075 0.155
3 2 0.05 0.075 0.156
4 2.15 0.05 0.07 0.15
5 2.15 0.15 0.0666666667 0.17
6 2.15 0.3 0.055 0.162
CELLS
)
[ -n "$line" ] || { echo "cells_t15.sh: no cell #$n (1-6)" >&2; exit 2; }
set -- $line "$@"
ls=$2; a=$3; lx=$4; ly=$5; shift 5
table=tables/r2_ls${ls}_a${a}.lcet
[ -f "$table" ] || [ "$ls,$a" != "2,0.05" ] || table=data/r2_ls2_a0.05.lcet
[ -f "$table" ] || { echo "cells_t15.sh: cell #$n: no $table (make tables TABLE_CELLS=$ls,$a)" >&2; exit 1; }
mkdir -p out/cells_t15
b=out/cells_t15/ls${ls}_a${a}_base.scene
sed -e "s|^table = .*|table = $table|" -e "s|^ramp_from = .*|ramp_from = 0.96|" -e "s|^Lx = .*|Lx = 0.07|" \
    -e "s|^Ly = .*|Ly = 0.15|" -e "s|^nx = .*|nx = 21|" -e "s|^ny = .*|ny = 45|" -e "s|^nz = .*|nz = 16|" "$base" > "$b"
echo "== cell #$n: lambda_s $ls, alpha $a, estimate ($lx, $ly), h = t/15"
exec "$cell" "$mode" -a "$lx" -b "$ly" --step-nodes 2 --coarse 0.667 --fine 1 --prefix "out/cells_t15/ls${ls}_a${a}" "$@" "$b"
