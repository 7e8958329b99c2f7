"""Numerical helpers shared by the core: sampled series (step, smoothing, block means,
decimation) and the BLAS thread guard. No I/O, no physics."""
