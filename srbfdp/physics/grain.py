"""Grain geometry: the design curve S_b = f(R) of a grain from its shape (MODEL.md: V = V0 + int f dR).

Two families:

- BATES (cylindrical core, optionally inhibited ends), analytic.
- Any 2D port (finocyl, or a circular core as a check) through a regression map: the port is
  rasterised on a square map over the grain diameter (openMotor's approach, 750 pixels), the
  signed Euclidean distance from the port boundary (``scipy.ndimage.distance_transform_edt``)
  is the web at which each point burns, the burning perimeter at web R is the length of the
  R-contour inside the casing (marching squares, ``contourpy``) and the port area follows from
  integrating the perimeter.

All functions are pure, SI, and take arrays of web where that makes sense.

The code is in :mod:`.grain_base` (BATES and the regression map), :mod:`.grain_ports` (star,
X core, C, D, moon burner) and :mod:`.grain_analytic` (rod and tube, end burner, conical);
this module gathers them.
"""

from .grain_base import (  # noqa: F401
    _BURNING_ENDS,
    burning_ends,
    bates_web_max,
    bates_burn_area,
    bates_curve,
    bates_free_volume,
    map_grid,
    finocyl_port_mask,
    port_regression,
    finocyl_distance,
    port_curve,
    finocyl_curve,
    combine_curves,
    MAP_DIM_DEFAULT,
    MAP_PAD,
)
from .grain_ports import (  # noqa: F401
    star_port_mask,
    star_distance,
    star_curve,
    x_core_distance,
    x_core_curve,
    c_grain_distance,
    c_grain_curve,
    c_grain_port_area,
    d_grain_distance,
    d_grain_curve,
    moon_burner_distance,
    moon_burner_curve,
)
from .grain_analytic import (  # noqa: F401
    rod_tube_web_max,
    rod_tube_burn_area,
    rod_tube_curve,
    end_burner_burn_area,
    end_burner_curve,
    conical_web_max,
    conical_burn_area,
    conical_curve,
)
