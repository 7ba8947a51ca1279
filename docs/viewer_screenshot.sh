#!/usr/bin/env bash
# docs/viewer.png: 12 s of rolling_to_sidewinding in the real viewer, the
# picture taken through the viewer's own gRPC API once its start-up
# notices have gone (needs `rerun-sdk==0.36.3`, `xvfb` and Mesa's Vulkan driver).
#
#     docs/viewer_screenshot.sh [SERPENS_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
serpens="${1:-target/release/serpens}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$serpens" run rolling_to_sidewinding --duration 12 --quiet --rrd "$work/run.rrd"
cat > "$work/shoot.sh" <<SHOOT
rerun "$work/run.rrd" --window-size 1600x1000 >"$work/viewer.log" 2>&1 &
sleep 25
python3 -c "import rerun.experimental as rrx; rrx.ViewerClient.connect('rerun+http://127.0.0.1:9876/proxy').save_screenshot('$work/viewer.png')"
sleep 5
kill %1
SHOOT
RERUN_ANALYTICS=0 timeout 120 xvfb-run -a -s '-screen 0 1600x1000x24' bash "$work/shoot.sh"
cp "$work/viewer.png" docs/viewer.png
echo "docs/viewer.png written"
