#!/usr/bin/env bash
# Renders a `handover report` page to a PNG with headless Chromium (Debian's `chromium`
# package: `apt-get install chromium`), the way docs/figures/report-standing.png was made.
# The page is self-contained (inline SVG), so Chromium runs with every network feature off.
#
# Usage: scripts/screenshot_report.sh REPORT.html OUT.png [WIDTH HEIGHT]
#   e.g. handover demo && scripts/screenshot_report.sh out/demo-*/report.html docs/figures/report-standing.png
# WIDTH x HEIGHT is the browser window (default 1000 x 1200); the PNG shows the top of the
# page in that window, which holds the summary and the first hand-over.
set -euo pipefail
html=${1:?usage: scripts/screenshot_report.sh REPORT.html OUT.png [WIDTH HEIGHT]}
png=${2:?usage: scripts/screenshot_report.sh REPORT.html OUT.png [WIDTH HEIGHT]}
width=${3:-1000}
height=${4:-1200}
[ -f "$html" ] || { echo "screenshot_report: $html: no such report" >&2; exit 1; }
browser=""
for b in chromium chromium-browser google-chrome; do
    if command -v "$b" > /dev/null; then browser=$b; break; fi
done
[ -n "$browser" ] || { echo "screenshot_report: no Chromium found (apt-get install chromium)" >&2; exit 1; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
mkdir -p "$(dirname "$png")"
png=$(cd "$(dirname "$png")" && pwd)/$(basename "$png")
url="file://$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
"$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --hide-scrollbars --user-data-dir="$profile" --window-size="$width,$height" \
    --screenshot="$png" "$url" 2> "$profile/stderr" || {
    cat "$profile/stderr" >&2
    exit 1
}
[ -s "$png" ] || { echo "screenshot_report: $browser wrote no $png" >&2; cat "$profile/stderr" >&2; exit 1; }
echo "screenshot: $png"
