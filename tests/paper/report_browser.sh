#!/usr/bin/env bash
# report.html in headless Chromium (Debian's chromium): it loads and every image shows.
# Usage: report_browser.sh MAKE_REPORT. Exits 77 (ctest: skipped) when chromium is absent.
set -euo pipefail
make_report=$1
chrome=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chrome" ]; then
  echo "chromium not found: skipped (apt-get install chromium)"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$make_report" "$dir/out"

# Loads a copy of the report, beside it so relative links resolve, with a script that records
# on the page how many images there are and which did not load; prints that record.
check() {
  local out=$1
  sed 's#</body>#<script>window.addEventListener("load",function(){var b=[],im=document.images;for(var i=0;i<im.length;i++){if(!(im[i].complete\&\&im[i].naturalWidth>0))b.push(im[i].getAttribute("src"));}document.body.setAttribute("data-images",im.length);document.body.setAttribute("data-missing",b.join(" ")||"none");});</script></body>#' \
    "$out/report.html" > "$out/report_check.html"
  if ! timeout 120 "$chrome" --headless --no-sandbox --disable-gpu --disable-background-networking \
      --disable-component-update --disable-sync --no-first-run --user-data-dir="$dir/profile" \
      --virtual-time-budget=5000 --dump-dom "file://$out/report_check.html" \
      > "$dir/dom.html" 2> "$dir/chrome.log"; then
    echo "chromium failed:"; cat "$dir/chrome.log"; exit 1
  fi
  grep -o 'data-images="[0-9]*" data-missing="[^"]*"' "$dir/dom.html" || {
    echo "the page did not finish loading:"; head -c 2000 "$dir/dom.html"; exit 1; }
}

got=$(check "$dir/out")
echo "report.html: $got"
[ "$got" = 'data-images="8" data-missing="none"' ] || { echo "FAIL: expected 8 images, none missing"; exit 1; }

# The check itself must catch a missing image.
cp -r "$dir/out" "$dir/broken"
rm "$dir/broken/fig3.png"
got=$(check "$dir/broken")
echo "without fig3.png: $got"
[ "$got" = 'data-images="8" data-missing="fig3.png"' ] || { echo "FAIL: the missing image went unnoticed"; exit 1; }
echo "1 passed, 0 failed"
