#!/usr/bin/env bash
# The paper's 14 cases (reports/ma2011/tables.json: Tables 2-4, 6, 7), simulated noise-free
# with the ma2011 preset (`simulate`, default settings) and diagnosed with `--rpm` by a model:
#   reports/twin/paper_cases.sh MODEL.rdxm|default|calibrated OUTDIR [SIGNALS]
# `calibrated`: for each (speed, k_b) of the cases, the machine's tight record (k_b1/k_b = 1,
# the same settings) calibrates a twin of SIGNALS signals (default 2000; `twin --baseline`),
# which reads the loose cases at that speed and k_b.
# Prints one line per case (truth class from k_b1/k_b, class read) and the exact count.
set -euo pipefail
model=$1; out=$2; signals=${3:-2000}; bin=${ROTORDX:-rotordx}
mkdir -p "$out"
here=$(cd "$(dirname "$0")/../.." && pwd)
python3 - "$here/reports/ma2011/tables.json" > "$out/cases.txt" <<'PY'
import json, sys
for i, c in enumerate(json.load(open(sys.argv[1]))):
    p = c["params"]
    print(i, p["rpm"], p["kb_n_m"], p["kb1_ratio"], p["delta1_um"], p["cbl_ns_m"])
PY
exact=0
while read -r i rpm kb ratio d1 cbl; do
  csv="$out/case$i.csv"
  [ -s "$csv" ] || "$bin" simulate --preset ma2011 --rpm "$rpm" --kb "$kb" --kb1-ratio "$ratio" \
      --delta1-um "$d1" --cbl "$cbl" --probes n6y,n6z --out "$csv" > /dev/null
  case "$model" in
    default) m=() ;;
    calibrated)
      twin="$out/twin_${rpm}_${kb}.rdxm"
      if [ ! -s "$twin" ]; then
        tight="$out/tight_${rpm}_${kb}.csv"
        "$bin" simulate --preset ma2011 --rpm "$rpm" --kb "$kb" --kb1-ratio 1 \
            --probes n6y,n6z --out "$tight" > /dev/null
        "$bin" twin --rotor "$here/models/rotors/ma2011.toml" --baseline "$tight" --rpm "$rpm" \
            --signals "$signals" --out "$twin" > "$twin.log" 2>&1
      fi
      m=(--model "$twin") ;;
    *) m=(--model "$model") ;;
  esac
  read_class=$("$bin" diagnose "$csv" --rpm "$rpm" "${m[@]}" --json 2>/dev/null \
      | python3 -c 'import json,sys; print(json.load(sys.stdin)["severity"])')
  truth=$(python3 -c "r=$ratio; print('tight' if r>=0.5 else 'slight' if r>=0.05 else 'moderate' if r>=0.01 else 'severe')")
  [ "$read_class" = "$truth" ] && exact=$((exact+1))
  echo "case $i: $rpm rev/min, k_b $kb, k_b1/k_b $ratio, δ1 $d1 µm: truth $truth, read $read_class"
done < "$out/cases.txt"
echo "class exact: $exact of 14"
