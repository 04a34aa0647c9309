"""Longitude / latitude to a mission's local metres: a tangent-plane projection on WGS84, and its error.

:class:`TangentPlane` is the local tangent-plane approximation used for kilometre-scale
work (the "flat-earth" or local equirectangular projection): about an origin (lon0, lat0),

    x = N(lat0) cos(lat0) (lon - lon0),    y = M(lat0) (lat - lat0)        (angles in radians)

east and north in metres, where N and M are the WGS84 ellipsoid's prime-vertical and meridional
radii of curvature at the origin. x depends on longitude only and y on latitude only, so a
regular longitude / latitude grid stays a regular grid in metres, and the grid's eastward /
northward velocities are the x / y velocities.

Its error grows with the distance from the origin: the east-west scale is exact on the origin's
latitude only, and meridians converge where the plane's north lines do not.
:meth:`TangentPlane.error_m` measures it: the distance between a point's projected position and
its true one, at its geodesic distance and azimuth from the origin (:func:`geodesic_inverse`,
Vincenty 1975). At 45 deg N it is 0.57 m at 2.5 km, 2.3 m at 5 km and 9.1 m at 10 km (the
largest over all azimuths; it grows as d^2 tan(lat0) / R).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WGS84_A_M", "WGS84_F", "TangentPlane", "geodesic_inverse", "wrap_longitude"]

WGS84_A_M = 6378137.0
"""WGS84 semi-major axis (m)."""
WGS84_F = 1.0 / 298.257223563
"""WGS84 flattening."""
_E2 = WGS84_F * (2.0 - WGS84_F)


def wrap_longitude(delta_deg):
    """A longitude difference (deg) wrapped into [-180, 180)."""
    return (np.asarray(delta_deg, dtype=float) + 180.0) % 360.0 - 180.0


def _check_origin(lon0: float, lat0: float) -> tuple[float, float]:
    lon0, lat0 = float(lon0), float(lat0)
    if not (math.isfinite(lon0) and math.isfinite(lat0)) or not -89.0 <= lat0 <= 89.0:
        raise ValueError(f"origin = ({lon0!r}, {lat0!r}): must be a finite (longitude, latitude) in degrees, |latitude| <= 89")
    return float(wrap_longitude(lon0)), lat0


class TangentPlane:
    """The local tangent-plane projection about ``(lon0, lat0)`` (degrees) on WGS84 (module docstring).

    Args:
        lon0: the origin's longitude (degrees east).
        lat0: the origin's latitude (degrees north), within 89 degrees of the equator.
    """

    def __init__(self, lon0: float, lat0: float):
        self.lon0, self.lat0 = _check_origin(lon0, lat0)
        phi = math.radians(self.lat0)
        w = math.sqrt(1.0 - _E2 * math.sin(phi) ** 2)
        self.prime_vertical_m = WGS84_A_M / w
        self.meridional_m = WGS84_A_M * (1.0 - _E2) / w**3
        self.metres_per_deg_lon = math.radians(1.0) * self.prime_vertical_m * math.cos(phi)
        self.metres_per_deg_lat = math.radians(1.0) * self.meridional_m

    def x_of(self, lon_deg) -> np.ndarray:
        """East (m) of longitudes (deg; any convention, 0-360 or -180-180: the difference is wrapped)."""
        return wrap_longitude(np.asarray(lon_deg, dtype=float) - self.lon0) * self.metres_per_deg_lon

    def y_of(self, lat_deg) -> np.ndarray:
        """North (m) of latitudes (deg)."""
        return (np.asarray(lat_deg, dtype=float) - self.lat0) * self.metres_per_deg_lat

    def forward(self, lon_deg, lat_deg) -> tuple[np.ndarray, np.ndarray]:
        """(east, north) in metres of points (deg)."""
        return self.x_of(lon_deg), self.y_of(lat_deg)

    def inverse(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """(longitude in [-180, 180), latitude) in degrees of points (m)."""
        lon = wrap_longitude(self.lon0 + np.asarray(x_m, dtype=float) / self.metres_per_deg_lon)
        return lon, self.lat0 + np.asarray(y_m, dtype=float) / self.metres_per_deg_lat

    def error_m(self, lon_deg, lat_deg) -> np.ndarray:
        """For each point (deg), the distance (m) between its projected position and its true one
        (its geodesic distance and azimuth from the origin, as east / north metres)."""
        lon = np.atleast_1d(np.asarray(lon_deg, dtype=float))
        lat = np.atleast_1d(np.asarray(lat_deg, dtype=float))
        x, y = self.forward(lon, lat)
        out = np.empty(len(lon))
        for i in range(len(lon)):
            s, azimuth = geodesic_inverse(self.lat0, self.lon0, lat[i], lon[i])
            out[i] = math.hypot(x[i] - s * math.sin(azimuth), y[i] - s * math.cos(azimuth))
        return out

    def describe(self) -> str:
        return (
            f"local tangent plane about ({self.lon0:.5f} E, {self.lat0:.5f} N) on WGS84: x east = "
            f"{self.metres_per_deg_lon:.1f} m per degree of longitude, y north = {self.metres_per_deg_lat:.1f} m per degree of latitude"
        )

    def __repr__(self) -> str:
        return f"TangentPlane(lon0={self.lon0!r}, lat0={self.lat0!r})"


def geodesic_inverse(
    lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float, tol: float = 1e-12, max_iter: int = 200
) -> tuple[float, float]:
    """Distance (m) and forward azimuth at point 1 (rad, clockwise from north) of the geodesic
    between two points on WGS84: Vincenty's inverse formula (Vincenty 1975, Survey Review 23).

    Accurate to well under a millimetre; it converges for all but nearly antipodal points (which
    a mission area never holds): those raise ``ValueError``.
    """
    a, f = WGS84_A_M, WGS84_F
    b = a * (1.0 - f)
    big_l = math.radians(float(wrap_longitude(lon2_deg - lon1_deg)))
    u1 = math.atan((1.0 - f) * math.tan(math.radians(lat1_deg)))
    u2 = math.atan((1.0 - f) * math.tan(math.radians(lat2_deg)))
    sin_u1, cos_u1, sin_u2, cos_u2 = math.sin(u1), math.cos(u1), math.sin(u2), math.cos(u2)
    lam = big_l
    for _ in range(max_iter):
        sin_lam, cos_lam = math.sin(lam), math.cos(lam)
        sin_sigma = math.hypot(cos_u2 * sin_lam, cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_lam)
        if sin_sigma == 0.0:
            return 0.0, 0.0  # the same point
        cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_lam
        sigma = math.atan2(sin_sigma, cos_sigma)
        sin_alpha = cos_u1 * cos_u2 * sin_lam / sin_sigma
        cos2_alpha = 1.0 - sin_alpha**2
        cos_2sm = cos_sigma - 2.0 * sin_u1 * sin_u2 / cos2_alpha if cos2_alpha else 0.0  # on the equator
        c = f / 16.0 * cos2_alpha * (4.0 + f * (4.0 - 3.0 * cos2_alpha))
        previous = lam
        lam = big_l + (1.0 - c) * f * sin_alpha * (sigma + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1.0 + 2.0 * cos_2sm**2)))
        if abs(lam - previous) < tol:
            break
    else:
        raise ValueError(
            f"geodesic_inverse: no convergence for ({lat1_deg}, {lon1_deg}) -> ({lat2_deg}, {lon2_deg}) (nearly antipodal)"
        )
    u_sq = cos2_alpha * (a * a - b * b) / (b * b)
    big_a = 1.0 + u_sq / 16384.0 * (4096.0 + u_sq * (-768.0 + u_sq * (320.0 - 175.0 * u_sq)))
    big_b = u_sq / 1024.0 * (256.0 + u_sq * (-128.0 + u_sq * (74.0 - 47.0 * u_sq)))
    delta_sigma = (
        big_b
        * sin_sigma
        * (
            cos_2sm
            + big_b
            / 4.0
            * (
                cos_sigma * (-1.0 + 2.0 * cos_2sm**2)
                - big_b / 6.0 * cos_2sm * (-3.0 + 4.0 * sin_sigma**2) * (-3.0 + 4.0 * cos_2sm**2)
            )
        )
    )
    distance = b * big_a * (sigma - delta_sigma)
    azimuth = math.atan2(cos_u2 * math.sin(lam), cos_u1 * sin_u2 - sin_u1 * cos_u2 * math.cos(lam))
    return distance, azimuth % (2.0 * math.pi)
