#!/bin/sh
# One unit cell on successively finer meshes, each started from the previous mesh's equilibrium
# (lce-fem interpolates a checkpoint of another mesh of the same slab: lce_fem_interpolate), for
# the mesh convergence of a cell's energy density.
#   usage: scripts/cell_meshes.sh CELL.scene OUTDIR D1 [D2 ...]
# CELL.scene is a finished cell run of lce-cell (its <out>.ckpt exists), e.g.
# out/cells_t15/ls2.15_a0.15_x-1_y+0.scene. Each Dk is a spacing h = t/Dk; the cell's Lx/h and Ly/h
# must be whole numbers (the same box on every mesh). Mesh k runs OUTDIR/t<Dk>.scene: the cell's
# scene with nx = Lx/h, ny = Ly/h, nz = Dk + 1, start = the previous mesh's checkpoint, no noise
# and no ramp (a ramped cell's last stage: f or lambda_s = ramp_to, or unload_to when it unloads),
# so it only relaxes the interpolated state. A mesh whose OUTDIR/t<Dk>_summary.txt exists is
# done; one with only a checkpoint is resumed (-r). Prints one line per mesh:
#   mesh t/D NXxNYxNZ: E/V ... (the last stage line of its log)
set -eu
[ $# -ge 3 ] || { sed -n '2,14p' "$0"; exit 2; }
cell=$1; dir=$2; shift 2
fem=${LCE_FEM:-bin/lce-fem}
[ -r "$cell" ] || { echo "cell_meshes.sh: cannot read $cell" >&2; exit 1; }
val() { awk -v k="$1" -F' *= *' '$1 == k { v = $2 } END { print v }' "$cell"; }
lx=$(val Lx); ly=$(val Ly); lz=$(val Lz); prev=$(val out).ckpt
[ -f "$prev" ] || { echo "cell_meshes.sh: $cell: no checkpoint $prev (run the cell first)" >&2; exit 1; }
ramp=$(val ramp); last=
case ${ramp:-none} in
    none) ;;
    f|lambda_s) last=$(val ramp_to); [ "$(val unload)" != 1 ] || last=$(val unload_to) ;;
    *) echo "cell_meshes.sh: $cell: ramp = $ramp: not f, lambda_s or none" >&2; exit 1 ;;
esac
# spacings NAME L D: L / (t/D) as a whole number (>= 2), else an error naming NAME
spacings() {
    awk -v l="$2" -v t="$lz" -v d="$3" 'BEGIN { n = l / t * d; r = int(n + 0.5); if (r < 2 || (n - r) > 1e-6 || (r - n) > 1e-6) exit 1; print r }' ||
        { echo "cell_meshes.sh: $1/h = $2/($lz/$3) is not a whole number" >&2; return 1; }
}
mkdir -p "$dir"
for d in "$@"; do
    nx=$(spacings Lx "$lx" "$d") || exit 1
    ny=$(spacings Ly "$ly" "$d") || exit 1
    nz=$((d + 1)); s=$dir/t$d.scene; o=$dir/t$d
    grep -v -e '^nx *=' -e '^ny *=' -e '^nz *=' -e '^out *=' -e '^start *=' -e '^noise' -e '^ramp' -e '^unload' \
        ${last:+-e "^$ramp *="} "$cell" > "$s"
    printf 'nx = %d\nny = %d\nnz = %d\nout = %s\nstart = %s\nnoise = 0\n' "$nx" "$ny" "$nz" "$o" "$prev" >> "$s"
    [ -z "$last" ] || printf '%s = %s\n' "$ramp" "$last" >> "$s"
    if [ ! -f "${o}_summary.txt" ]; then
        r=; [ -f "$o.ckpt" ] && r=-r
        "$fem" $r "$s" > "$o.stdout" 2>&1 || { echo "cell_meshes.sh: $s failed (see $o.stdout)" >&2; exit 3; }
    fi
    printf 'mesh t/%s %dx%dx%d: %s\n' "$d" "$nx" "$ny" "$nz" "$(grep -v '^#' "$o.log" | tail -1)"
    prev=$o.ckpt
done
