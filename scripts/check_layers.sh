#!/usr/bin/env bash
# Layer check: every source folder may include only its own headers and those of the layers
# below it, in the order declared in the top CMakeLists.txt and docs/architecture.md:
#   base <- engine <- analysis <- silo <- measure <- io <- figures <- config <- run <- study
#        <- paper <- cli
# A public header (include/siloflow/NAME.h) belongs to the layer that implements it (the map
# below; a header missing from it is an error, so a new header gets a place). Fails (exit 1)
# listing every include that points upwards; two folders including each other always show up,
# since one of the two includes points upwards.
set -euo pipefail
cd "$(dirname "$0")/.."

layers=(base engine analysis silo measure io figures config run study paper cli)
declare -A rank
for i in "${!layers[@]}"; do rank[${layers[$i]}]=$i; done

declare -A owner=(
  [status]=base
  [engine]=engine
  [analysis]=analysis [nlfit]=analysis [beverloo]=analysis [arch]=analysis
  [silo]=silo
  [flow_rate]=measure [fields]=measure [profiles]=measure [overlap]=measure
  [avalanches]=measure [contacts]=measure
  [io]=io [fields_io]=io [text]=io [run_record]=io [clog_io]=io
  [figures]=figures
  [config]=config
  [run]=run
  [study]=study
  [paper]=paper
)

bad=0
# The layer of an included path ("siloflow/NAME.h" or "FOLDER/file.h"), or "" when it is not
# a project header (a system header, or a file of the including folder).
layer_of() {
  local inc=$1
  case $inc in
    siloflow/*.h)
      local name=${inc#siloflow/}; name=${name%.h}
      if [[ -z ${owner[$name]+x} ]]; then
        echo "?$name"
      else
        echo "${owner[$name]}"
      fi ;;
    */*)
      local dir=${inc%%/*}
      if [[ -n ${rank[$dir]+x} ]]; then echo "$dir"; else echo ""; fi ;;
    *) echo "" ;;
  esac
}

check_file() {
  local file=$1 layer=$2
  local inc dep
  while IFS= read -r inc; do
    dep=$(layer_of "$inc")
    [[ -z $dep ]] && continue
    if [[ $dep == \?* ]]; then
      echo "check_layers: $file includes $inc, a header with no layer in scripts/check_layers.sh"
      bad=1
    elif (( ${rank[$dep]} > ${rank[$layer]} )); then
      echo "check_layers: $file ($layer) includes $inc ($dep, a layer above it)"
      bad=1
    fi
  done < <(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$file")
}

for layer in "${layers[@]}"; do
  [[ -d src/$layer ]] || { echo "check_layers: src/$layer is missing"; bad=1; continue; }
  while IFS= read -r -d '' f; do
    check_file "$f" "$layer"
  done < <(find "src/$layer" -type f \( -name '*.c' -o -name '*.h' -o -name '*.cpp' \) -print0)
done
# Source folders that are not in the order.
for d in src/*/; do
  d=${d%/}; d=${d#src/}
  [[ -n ${rank[$d]+x} ]] || { echo "check_layers: src/$d is not in the layer order"; bad=1; }
done
# Public headers: each in the map, including nothing above its own layer.
for h in include/siloflow/*.h; do
  name=$(basename "$h" .h)
  if [[ -z ${owner[$name]+x} ]]; then
    echo "check_layers: $h has no layer in scripts/check_layers.sh"
    bad=1
    continue
  fi
  check_file "$h" "${owner[$name]}"
done

if (( bad )); then
  echo "check_layers: FAILED (order: ${layers[*]})"
  exit 1
fi
echo "check_layers: ok (${#layers[@]} layers: ${layers[*]})"
