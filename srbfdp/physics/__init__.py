"""Pure physics: gas dynamics, burn law, ablation, hole geometry, heat transfer. SI, numpy, no I/O."""
