#!/usr/bin/env bash
# `siloflow run --movie`: a small discharge gives an H.264 movie.mp4 with one frame per 1/25 s
# of discharge; without ffmpeg on the PATH the run is refused up front with a clear message.
# Usage: movie.sh SILOFLOW. Exits 77 (ctest: skipped) when ffmpeg is absent.
set -euo pipefail
siloflow=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
small=(--set grains.count=150 --set silo.height=40 --set silo.aperture=8 --set fields.enabled=false)

# Without ffmpeg: usage error, nothing run.
set +e
PATH=/nonexistent "$siloflow" run "${small[@]}" --movie --out "$dir/none" > "$dir/none.log" 2>&1
rc=$?
set -e
cat "$dir/none.log"
[ "$rc" = 2 ] || { echo "FAIL: exit $rc without ffmpeg, 2 expected"; exit 1; }
grep -q "ffmpeg" "$dir/none.log" || { echo "FAIL: the message does not name ffmpeg"; exit 1; }
[ ! -e "$dir/none/summary.json" ] || { echo "FAIL: a run was made without ffmpeg"; exit 1; }

if ! command -v ffmpeg > /dev/null; then
  echo "ffmpeg not found: the movie itself is skipped (apt-get install ffmpeg)"
  exit 77
fi
"$siloflow" run "${small[@]}" --movie --quiet --out "$dir/run"
head -c 12 "$dir/run/movie.mp4" | grep -q "ftyp" || { echo "FAIL: movie.mp4 is not an MP4"; exit 1; }
[ ! -e "$dir/run/movie_frames" ] || { echo "FAIL: the frames were left behind"; exit 1; }
frames=$(sed -n 's/.*"frames":[[:space:]]*\([0-9]*\).*/\1/p' "$dir/run/summary.json" | head -1)
dt=$(sed -n 's/.*"discharge_time":[[:space:]]*\([0-9.e+-]*\).*/\1/p' "$dir/run/summary.json" | head -1)
echo "movie.mp4: $frames frames for a discharge of $dt s"
# One frame per 1/25 s from the opening to the end, the first at the opening.
awk -v f="$frames" -v t="$dt" 'BEGIN { n = int(t * 25 + 1e-9) + 1; exit !(f == n || f == n - 1 || f == n + 1) }' \
  || { echo "FAIL: $frames frames, about $dt * 25 expected"; exit 1; }
if command -v ffprobe > /dev/null; then
  got=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=codec_name,nb_read_frames \
        -of csv=p=0 "$dir/run/movie.mp4")
  echo "ffprobe: $got"
  [ "$got" = "h264,$frames" ] || { echo "FAIL: ffprobe reads '$got', h264,$frames expected"; exit 1; }
fi
echo "1 passed, 0 failed"
