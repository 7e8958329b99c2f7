"""Diagnosis: Algorithm C reconstruction, calibration, onset detection, fault mode, thrust."""
