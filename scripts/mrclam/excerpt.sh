#!/bin/sh
# Cuts the excerpt fixtures/mrclam/dataset6-excerpt/ out of UTIAS MRCLAM dataset 6
# (Leung, Halpern, Barfoot, Liu, IJRR 30(8) 2011): robots 1 and 2, every record with
#   FROM <= time < TO   (UNIX seconds; default t0 + 660 s to t0 + 710 s, t0 = 1248444175.103,
#                        the first ground-truth stamp of the dataset)
# of Robot{1,2}_{Groundtruth,Odometry,Measurement}.dat, header lines kept, records
# copied byte for byte; Barcodes.dat and Landmark_Groundtruth.dat copied whole.
#
# usage: scripts/mrclam/excerpt.sh DATASET6_DIR [OUT_DIR] [FROM] [TO]
set -eu
src=${1:?usage: excerpt.sh DATASET6_DIR [OUT_DIR] [FROM] [TO]}
out=${2:-fixtures/mrclam/dataset6-excerpt}
from=${3:-1248444835.103}
to=${4:-1248444885.103}
mkdir -p "$out"
cp "$src/Barcodes.dat" "$src/Landmark_Groundtruth.dat" "$out/"
for r in 1 2; do
  for kind in Groundtruth Odometry Measurement; do
    f="Robot${r}_${kind}.dat"
    awk -v from="$from" -v to="$to" '/^[[:space:]]*#/ { print; next } ($1 + 0 >= from + 0 && $1 + 0 < to + 0) { print }' \
      "$src/$f" > "$out/$f"
  done
done
