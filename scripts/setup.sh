#!/usr/bin/env bash
# Installs what siloflow needs on Debian 12 (Debian packages only). Safe to run again.
#   scripts/setup.sh           build and test dependencies
#   scripts/setup.sh --slurm   also Slurm and munge, for cluster runs and their integration test
set -euo pipefail
want_slurm=0
for a in "$@"; do
  case "$a" in
    --slurm) want_slurm=1 ;;
    -h|--help) sed -n '2,5p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$a' (allowed: --slurm)" >&2; exit 2 ;;
  esac
done
# clang and libclang-rt-14-dev (its libFuzzer and sanitizer runtimes): scripts/fuzz.sh.
pkgs=(build-essential g++ cmake pkg-config
      libgsl-dev libcairo2-dev libplplot-dev plplot-driver-cairo libgeos-dev
      libbox2d-dev libcjson-dev libcmocka-dev fonts-dejavu-core ffmpeg chromium
      clang libclang-rt-14-dev)
if [ "$want_slurm" = 1 ]; then
  pkgs+=(slurmctld slurmd slurm-client munge)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#pkgs[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" = 0 ] || SUDO=sudo
echo "setup.sh: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
