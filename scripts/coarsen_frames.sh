#!/bin/sh
# Height-map frames of a long lce-fem run at stated intervals, until lce-fem has a frame key of its
# own: the run is cut every STEPS steps by the scene key stop_after (lce-fem then writes <out>.ckpt
# and exits 130) and resumed with -r (checkpoints hold u, v and the solver state, so the cut run is
# the unbroken one); after each piece bin/lce-frames turns the checkpoint into <out>_frame_<K>.png
# (height/t, colour range -RANGE..RANGE) and a row of <out>_frame_waves.csv (amplitude, the two
# strongest wave vectors, a1/t, a2/t). lce-fem checks stop_after every min(log_every, 100) steps,
# so STEPS is in effect rounded up to a multiple of that.
#   usage: scripts/coarsen_frames.sh SCENE STEPS MAX_FRAMES [RANGE]     (RANGE default 0.3)
#   e.g.   nice scripts/coarsen_frames.sh scenes/r2_coarsen10.scene 500 80
#   frames to a movie (not needed by the project): ffmpeg -i out/r2_coarsen10_frame_%04d.png m5.mp4
# Environment: LCE_FEM (default bin/lce-fem), LCE_FRAMES (default bin/lce-frames),
#   RESUME=1 continues from an existing <out>.ckpt and appends frames after the last one.
set -eu
[ $# -ge 3 ] || { sed -n '2,15p' "$0"; exit 2; }
scene=$1; steps=$2; nmax=$3; range=${4:-0.3}
fem=${LCE_FEM:-bin/lce-fem}; frames=${LCE_FRAMES:-bin/lce-frames}
case $steps in ''|*[!0-9]*) echo "coarsen_frames.sh: STEPS '$steps' is not a positive integer" >&2; exit 2;; esac
case $nmax in ''|*[!0-9]*) echo "coarsen_frames.sh: MAX_FRAMES '$nmax' is not a positive integer" >&2; exit 2;; esac
[ -r "$scene" ] || { echo "coarsen_frames.sh: cannot read $scene" >&2; exit 1; }
out=$(sed -n 's/^[[:space:]]*out[[:space:]]*=[[:space:]]*\([^#[:space:]]*\).*/\1/p' "$scene" | tail -n 1)
[ -n "$out" ] || { echo "coarsen_frames.sh: $scene has no 'out = ...' line" >&2; exit 1; }
mkdir -p "$(dirname "$out")"
fs="${out}_frames.scene"
{ cat "$scene"; printf '\n# scripts/coarsen_frames.sh: a frame every %s steps\nstop_after = %s\n' "$steps" "$steps"; } > "$fs"
trap 'echo "coarsen_frames.sh: interrupted; continue with RESUME=1" >&2; exit 130' INT
k=1; resume=""
if [ "${RESUME:-0}" = 1 ] && [ -f "$out.ckpt" ]; then
  resume="-r"
  [ -f "${out}_frame_waves.csv" ] && k=$(( $(wc -l < "${out}_frame_waves.csv") ))
else
  rm -f "${out}_frame_waves.csv"
fi
n=0
while [ $n -lt "$nmax" ]; do
  set +e; "$fem" $resume "$fs"; rc=$?; set -e
  resume="-r"
  if [ $rc -ne 0 ] && [ $rc -ne 130 ]; then echo "coarsen_frames.sh: lce-fem failed (exit $rc)" >&2; exit $rc; fi
  "$frames" -o "${out}_frame" --range "$range" --first $k "$fs" "$out.ckpt"
  [ $rc -eq 0 ] && { echo "coarsen_frames.sh: the run finished (frame $k)"; exit 0; }
  k=$((k + 1)); n=$((n + 1))
done
echo "coarsen_frames.sh: $nmax frames written; continue with RESUME=1"
