#!/usr/bin/env bash
# Regenerates the sample firings from the demo design with the LDPM simulator.
# Run from the repository root: bash sample_firings/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")"
cp ../configs/subscale-demo.yaml motor.yaml
common=(--motor motor.yaml --rate 1000 --pressure-noise 0.002 --thrust-noise 0.003 --force)
# nominal: no breach
srbfdp simulate "${common[@]}" --out nominal.csv --seed 11
# forward-closure breach at the rim of the port-closure disk: onset 3 s, 1 mm hole, 0.5 s heating delay,
# then the radius grows at 2 mm/s (the jet points forward: it takes thrust off the load cell)
srbfdp simulate "${common[@]}" --out forward_breach.csv --seed 12 \
  --fault port_closure --onset 3s --initial-radius 1mm --delay 0.5s --erosion-rate 2mm/s
# side-wall breach growing by the heat-transfer law of the steel case (delay and speed from the design)
srbfdp simulate "${common[@]}" --out side_breach.csv --seed 13 \
  --fault side_wall --onset 2s --initial-radius 2mm
