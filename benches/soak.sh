#!/usr/bin/env bash
# Realtime soak: `armhil run` of the paper's scenario for SOAK_SECONDS (default 600), sampling
# the resident memory of armhil-plant and armhil-controller every second. Prints the RSS at
# start and end, the growth, the recorder drops and the deadline compliance; exits non-zero on
# a crash, memory growth above SOAK_MAX_GROWTH_KB (default 1024) or dropped rows.
#
#   cargo build --release && benches/soak.sh            # 10 minutes
#   SOAK_SECONDS=60 benches/soak.sh                       # a quick one
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${SOAK_SECONDS:-600}
max_growth_kb=${SOAK_MAX_GROWTH_KB:-1024}
out=${SOAK_OUT:-target/soak}
rm -rf "$out" && mkdir -p "$out"
target/release/armhil run --prefix soak --duration "$seconds" --require 0 --out "$out" > "$out/run.log" 2>&1 &
run_pid=$!
rss() { awk '/VmRSS/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo 0; }
echo "t_s,plant_rss_kb,controller_rss_kb" > "$out/rss.csv"
sleep 2
plant=$(pgrep -f "armhil-plant --prefix soak" | head -1)
controller=$(pgrep -f "armhil-controller --prefix soak" | head -1)
t=0
while kill -0 "$run_pid" 2>/dev/null; do
  echo "$t,$(rss "$plant"),$(rss "$controller")" >> "$out/rss.csv"
  sleep 1
  t=$((t + 1))
done
wait "$run_pid" || true
# Compare the RSS after the first 10 s (warm) with the last sample taken while both ran.
first=$(awk -F, 'NR == 12 { print $2 + $3 }' "$out/rss.csv")
last=$(awk -F, '$2 > 0 && $3 > 0 { v = $2 + $3 } END { print v }' "$out/rss.csv")
growth=$((last - first))
drops=$(python3 -c "import json; print(json.load(open('$out/report.json'))['rows_dropped'])")
compliance=$(python3 -c "import json; r = json.load(open('$out/report.json')); print(f\"{r['compliance_percent']:.3f} % of {r['ticks']} ticks, {r['missed']} misses\")")
rows=$(python3 -c "import json; print(json.load(open('$out/report.json'))['rows_written'])")
echo "soak: ${seconds} s; RSS plant+controller ${first} kB at 10 s, ${last} kB at the end (growth ${growth} kB)"
echo "soak: recorder ${rows} rows written, ${drops} dropped; compliance ${compliance}"
status=0
[ "$growth" -le "$max_growth_kb" ] || { echo "soak: FAIL memory grew by ${growth} kB"; status=1; }
[ "$drops" -eq 0 ] || { echo "soak: FAIL ${drops} rows dropped"; status=1; }
exit $status
