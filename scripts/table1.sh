#!/usr/bin/env bash
# Table 1 of Gonzalez & Polak (2010) reproduced with the paper's protocol: psi(r) for
# r = 23, 25, 27 m from 5000 vectors of I(r) per r (SAMPLES overrides), then the table
# beside the paper's. Usage: scripts/table1.sh [CLI] [OUT_DIR]
# Every phi3 evaluation is kept in OUT_DIR's store: a rerun (or a killed run restarted)
# reuses them and prints the identical table.
set -euo pipefail
cli=${1:-build/apps/fleetrhc/fleetrhc}
out=${2:-build/demo/table1}
samples=${SAMPLES:-5000}
mkdir -p "$out"
"$cli" psi examples/paper_drones.yaml --r 23,25,27 --samples "$samples" --out "$out" \
  --json "$out/psi.json" | tee "$out/table.txt"
echo
echo "Table 1 beside the paper (psi in metres, grid-point separation (41), $samples vectors of I(r) per r):"
awk 'BEGIN { p[23] = 3.6306; p[25] = 4.3654; p[27] = 4.6679;
             printf "%6s  %10s  %10s  %10s  %10s\n", "r (m)", "paper", "fleetrhc", "certified", "time (s)" }
     ($1 in p) { printf "%6s  %10.4f  %10.4f  %10s  %10s\n", $1, p[$1], $2, $5, $7 }' "$out/table.txt"
echo "Worst-case figures: $out/psi_r23.png, psi_r25.png, psi_r27.png (and .svg); results: $out/psi.json"
