"""Ocean-model currents as downloaded (plumesim.fields.ocean): files written in Copernicus Marine's,
HYCOM's and NEMO's conventions, the projection and its error, CF times and calendars, fill values
and land, the selection read before loading, and a mission flown in such a current."""

import dataclasses
import math

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
cftime = pytest.importorskip("cftime")
h5py = pytest.importorskip("h5py")

import tasks  # noqa: E402
from plumesim.fields.geodesy import TangentPlane, geodesic_inverse  # noqa: E402
from plumesim.fields.gridded import GriddedCurrent  # noqa: E402
from plumesim.mission.policy import PlannerPolicy  # noqa: E402
from plumesim.mission.registry import get_scenario  # noqa: E402

LON0, LAT0 = -4.75, 48.25  # off Brest
STEP_DEG = 1.0 / 120.0  # a 1/120 deg grid (Copernicus Marine's regional products: 1/36 to 1/120 deg)


def _linear(lon, lat, depth, hours):
    """A current linear in each coordinate (so multilinear interpolation reproduces it exactly), m s-1."""
    u = 0.20 + 3.0 * (lon - LON0) - 2.0 * (lat - LAT0) - 0.002 * depth + 0.01 * hours
    v = -0.10 + 1.5 * (lon - LON0) + 4.0 * (lat - LAT0) + 0.001 * depth - 0.005 * hours
    return u, v


def _copernicus(
    path,
    *,
    n_lon=41,
    n_lat=31,
    depths=(0.494, 1.541, 2.646, 5.078, 9.573, 11.405, 13.467, 18.496),
    hours=(0.0, 6.0, 12.0, 18.0),
    t0="2024-03-01T00:00:00",
    land=None,
    packed=False,
    field=_linear,
    lon=None,
    names=("uo", "vo"),
    calendar="gregorian",
    units="hours since 1950-01-01 00:00:00",
):
    """A file as the Copernicus Marine toolbox writes one: (time, depth, latitude, longitude), CF attributes."""
    lon = LON0 + STEP_DEG * (np.arange(n_lon) - n_lon // 2) if lon is None else np.asarray(lon)
    lat = LAT0 + STEP_DEG * (np.arange(n_lat) - n_lat // 2)
    depth = np.asarray(depths, dtype=float)
    hours = np.asarray(hours, dtype=float)
    hh, dd, la, lo = np.meshgrid(hours, depth, lat, lon, indexing="ij")
    u, v = field(lo, la, dd, hh)
    if land is not None:
        dry = np.broadcast_to(land(lo, la, dd), u.shape)
        u, v = np.where(dry, np.nan, u), np.where(dry, np.nan, v)
    if calendar in ("gregorian", "standard", "proleptic_gregorian"):
        times = np.datetime64(t0, "ns") + (hours * 3600e9).astype("timedelta64[ns]")
    else:
        base = cftime.datetime(*map(int, t0[:10].split("-")), calendar=calendar)
        times = np.array([base + __import__("datetime").timedelta(hours=h) for h in hours])
    dims = ("time", "depth", "latitude", "longitude")
    ds = xr.Dataset(
        {
            names[0]: (
                dims,
                u.astype(np.float32),
                {
                    "standard_name": "eastward_sea_water_velocity",
                    "long_name": "Eastward velocity",
                    "units": "m s-1",
                    "valid_min": -5.0,
                    "valid_max": 5.0,
                },
            ),
            names[1]: (
                dims,
                v.astype(np.float32),
                {
                    "standard_name": "northward_sea_water_velocity",
                    "long_name": "Northward velocity",
                    "units": "m s-1",
                    "valid_min": -5.0,
                    "valid_max": 5.0,
                },
            ),
        },
        coords={
            "time": ("time", times, {"standard_name": "time", "long_name": "Time", "axis": "T"}),
            "depth": (
                "depth",
                depth.astype(np.float32),
                {"standard_name": "depth", "long_name": "Depth", "units": "m", "positive": "down", "axis": "Z"},
            ),
            "latitude": (
                "latitude",
                lat.astype(np.float32),
                {"standard_name": "latitude", "units": "degrees_north", "axis": "Y"},
            ),
            "longitude": (
                "longitude",
                lon.astype(np.float32),
                {"standard_name": "longitude", "units": "degrees_east", "axis": "X"},
            ),
        },
        attrs={"Conventions": "CF-1.6", "source": "MERCATOR PSY4QV3R1", "institution": "Mercator Ocean International"},
    )
    encoding = {"time": {"units": units, "calendar": calendar, "dtype": "float64"}}
    for n in names:
        encoding[n] = (
            {"dtype": "int16", "scale_factor": 0.000610370188951492, "add_offset": 0.0, "_FillValue": np.int16(-32767)}
            if packed
            else {"dtype": "float32", "_FillValue": np.float32(np.nan), "zlib": True}
        )
    ds.to_netcdf(path, engine="h5netcdf", encoding=encoding)
    return path


def _metres_per_degree(lat):
    """Metres per degree of longitude and of latitude at ``lat``, from the geodesic (independent of the projection)."""
    d = 1e-4
    return geodesic_inverse(lat, 0.0, lat, d)[0] / d, geodesic_inverse(lat - d / 2, 0.0, lat + d / 2, 0.0)[0] / d


def test_a_copernicus_file_reads_in_local_metres(tmp_path):
    path = _copernicus(tmp_path / "cmems_mod_ibi_phy_anfc_0.027deg-3D_PT1H-m.nc")
    with h5py.File(path) as f:  # on disk as the toolbox writes it: hours since 1950, float32 with NaN fill
        assert str(f["time"].attrs["units"]).startswith("hours since 1950-01-01") and f["time"].dtype == np.float64
        assert f["uo"].dtype == np.float32 and np.isnan(f["uo"].attrs["_FillValue"])
    current = GriddedCurrent.open(path, origin=(LON0, LAT0))
    geo = current.geo
    assert geo.variables == ("uo", "vo") and geo.shape == (4, 8, 31, 41) and geo.calendar in ("gregorian", "standard")
    assert geo.times[0] == "2024-03-01T00:00:00" and geo.times[-1] == "2024-03-01T18:00:00"
    mx, my = _metres_per_degree(LAT0)
    rng = np.random.default_rng(4)
    # world points (east, north, z up) inside the grid, at 3 h 20 min into the mission
    pts = np.c_[rng.uniform(-1500, 1500, 200), rng.uniform(-1100, 1100, 200), -rng.uniform(0.5, 18.4, 200)]
    current.step(t=0.0, dt=12000.0)
    got = current.sample(pts)
    u, v = _linear(LON0 + pts[:, 0] / mx, LAT0 + pts[:, 1] / my, -pts[:, 2], 12000.0 / 3600.0)
    # float32 storage (1e-7 relative) and the projection's scale (exact at the origin's latitude, 1e-5 relative off it)
    np.testing.assert_allclose(got[:, 0], u, atol=2e-4)
    np.testing.assert_allclose(got[:, 1], v, atol=2e-4)
    assert np.all(got[:, 2] == 0.0)
    # the depth axis is positive down: z = -depth (a wrong sign would read the 18 m level at 0.5 m)
    assert current.grid_bounds["z"] == pytest.approx((-18.496, -0.494), abs=1e-4)


def test_rotation_turns_the_world_and_the_velocities(tmp_path):
    path = _copernicus(tmp_path / "c.nc")
    east = GriddedCurrent.open(path, origin=(LON0, LAT0))
    turned = GriddedCurrent.open(path, origin=(LON0, LAT0), rotation_deg=30.0)
    a = math.radians(30.0)
    p_east = np.array([[400.0, -300.0, -5.0]])
    # the same water: world (x, y) of the turned frame is east/north turned by -30 deg
    rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    p_turned = np.c_[p_east[:, :2] @ rot.T, p_east[:, 2]]
    ve, vt = east.sample(p_east)[0], turned.sample(p_turned)[0]
    np.testing.assert_allclose(vt[:2], rot @ ve[:2], rtol=1e-12, atol=1e-12)
    assert np.hypot(*vt[:2]) == pytest.approx(np.hypot(*ve[:2]))


def test_hycom_packed_values_fill_and_a_longitude_seam(tmp_path):
    # HYCOM: water_u / water_v packed in int16 with a fill value, longitudes 0-360; the area crosses 0 deg E
    lon = np.r_[np.arange(359.8, 360.0, 0.04), np.arange(0.0, 0.2, 0.04)]
    seam = lambda lo, la, dd, hh: (0.3 + 0.0 * lo, -0.2 + 0.5 * (la - LAT0))  # noqa: E731
    path = _copernicus(
        tmp_path / "hycom.nc",
        lon=lon,
        n_lat=11,
        names=("water_u", "water_v"),
        packed=True,
        field=seam,
        land=lambda lo, la, dd: dd > 10.0,
        units="hours since 2000-01-01 00:00:00",
    )
    with h5py.File(path) as f:
        assert f["water_u"].dtype == np.int16 and f["water_u"].attrs["_FillValue"] == -32767
    current = GriddedCurrent.open(path, origin=(0.0, LAT0), area=((-3000.0, 3000.0), (-1000.0, 1000.0)))
    xs = current._grid.x
    assert np.all(np.diff(xs) > 0) and xs[0] < -3000.0 < 3000.0 < xs[-1]  # the nodes either side of 0 deg, in order
    got = current.sample([[-2500.0, 300.0, -4.0], [2500.0, -300.0, -9.0]])
    mx, my = _metres_per_degree(LAT0)
    np.testing.assert_allclose(got[:, 0], 0.3, atol=3.1e-4)  # the packing's step: 0.00061 m/s
    np.testing.assert_allclose(got[:, 1], -0.2 + 0.5 * np.array([300.0, -300.0]) / my, atol=3.1e-4)
    assert current.geo.dry_fraction == pytest.approx(3 / 8)  # the three levels below 10 m are fill
    with pytest.raises(ValueError, match=r"below the seabed.*0\.\d+ E|on land or below the seabed"):
        current.sample([[0.0, 0.0, -15.0]])


def _island(lo, la, dd):
    """Land: a square island 6 x 6 cells, at every depth."""
    return (np.abs(lo - (LON0 + 8 * STEP_DEG)) < 3.01 * STEP_DEG) & (np.abs(la - LAT0) < 3.01 * STEP_DEG) & (dd >= 0)


def test_a_vehicle_over_land_is_an_error_and_the_coast_uses_its_wet_nodes(tmp_path):
    uniform = lambda lo, la, dd, hh: (0.25 + 0.0 * lo, 0.05 + 0.0 * lo)  # noqa: E731
    path = _copernicus(tmp_path / "island.nc", land=_island, field=uniform)
    current = GriddedCurrent.open(path, origin=(LON0, LAT0))
    mx, my = _metres_per_degree(LAT0)
    centre = np.array([8 * STEP_DEG * mx, 0.0, -5.0])
    with pytest.raises(
        ValueError, match=r"\(-4\.68333 E, 48\.25000 N\) is on land or below the seabed.*a vehicle cannot be there"
    ):
        current.sample([centre])
    # a third of a cell off the coast (node 5 of the island's row is its first dry one): two thirds of the cell's
    # weight is wet, and the wet nodes alone make the value (0.25 x 2/3 if the land counted as still water)
    edge = LON0 + (8 - 3) * STEP_DEG
    off = np.array([[(edge - 2 * STEP_DEG / 3 - LON0) * mx, 0.0, -5.0]])
    np.testing.assert_allclose(current.sample(off)[0], [0.25, 0.05, 0.0], rtol=1e-6)
    # two thirds of a cell off it: one third wet, on land (the coast is where half the weight is wet)
    with pytest.raises(ValueError, match=r"0\.33 of its grid cell's weight is on wet nodes"):
        current.sample([[(edge - STEP_DEG / 3 - LON0) * mx, 0.0, -5.0]])
    still = GriddedCurrent.open(path, origin=(LON0, LAT0), on_land="still")
    np.testing.assert_array_equal(still.sample([centre]), [[0.0, 0.0, 0.0]])


@pytest.mark.parametrize(
    "calendar, t0, hours, window, start, frames, seconds",
    # 2024 is a leap year, but not in the noleap calendar: Feb 28 12:00 to Mar 1 is 12 h there
    [
        (
            "noleap",
            "2024-02-27",
            (0.0, 24.0, 48.0, 72.0),
            ("2024-02-28T12:00", "2024-03-01T12:00"),
            None,
            ("2024-02-28", "2024-03-01", "2024-03-02"),
            (-43200.0, 43200.0, 129600.0),
        ),
        (
            "360_day",
            "2023-02-29",
            (0.0, 24.0, 48.0),
            ("2023-02-30", "2023-03-01"),
            "2023-02-30T12:00",
            ("2023-02-30", "2023-03-01"),
            (-43200.0, 43200.0),
        ),
    ],
)
def test_calendars_and_the_time_window(tmp_path, calendar, t0, hours, window, start, frames, seconds):
    path = _copernicus(tmp_path / f"{calendar}.nc", hours=hours, t0=t0, calendar=calendar, units=f"hours since {t0} 00:00:00")
    current = GriddedCurrent.open(path, origin=(LON0, LAT0), time_window=window, start=start)
    assert tuple(t[:10] for t in current.geo.times) == frames
    np.testing.assert_allclose(current._grid.times, seconds)
    assert current.geo.calendar == calendar


def test_dates_that_a_calendar_has_not_are_refused(tmp_path):
    path = _copernicus(tmp_path / "g.nc")
    with pytest.raises(ValueError, match=r"start = '2024-02-30': not a date"):
        GriddedCurrent.open(path, start="2024-02-30")
    with pytest.raises(ValueError, match=r"time_window .* lies outside the file's"):
        GriddedCurrent.open(path, time_window=("2025-01-01", "2025-01-02"))
    with pytest.raises(ValueError, match="must not precede"):
        GriddedCurrent.open(path, time_window=("2024-03-01T12:00", "2024-03-01"))


class _Basin(xr.backends.BackendArray):
    """A velocity component of a whole ocean basin, never held in memory: values made for the nodes read, and counted."""

    def __init__(self, shape, lon, lat, depth, hours, comp):
        self.shape, self.dtype = shape, np.dtype("float32")
        self.axes, self.comp, self.read = (hours, depth, lat, lon), comp, 0

    def __getitem__(self, key):
        from xarray.core import indexing

        return indexing.explicit_indexing_adapter(key, self.shape, indexing.IndexingSupport.OUTER, self._read)

    def _read(self, key):
        hh, dd, la, lo = np.meshgrid(*(a[k] for a, k in zip(self.axes, key)), indexing="ij")
        self.read += hh.size
        return _linear(lo, la, dd, hh)[self.comp].astype(np.float32)


def test_only_the_area_and_the_window_are_read(tmp_path):
    from xarray.core import indexing

    # a 1/12 deg North Atlantic of 40 x 30 deg, 50 levels, 240 hourly frames: 8.3e8 nodes a component
    lon = np.arange(-40.0, 0.0, 1.0 / 12.0)
    lat = np.arange(30.0, 60.0, 1.0 / 12.0)
    depth = np.geomspace(0.5, 5000.0, 50)
    hours = np.arange(240.0)
    shape = (len(hours), len(depth), len(lat), len(lon))
    arrays = [_Basin(shape, lon, lat, depth, hours, k) for k in (0, 1)]
    attrs = {"units": "m s-1"}
    ds = xr.Dataset(
        {
            "uo": xr.Variable(
                ("time", "depth", "latitude", "longitude"),
                indexing.LazilyIndexedArray(arrays[0]),
                {**attrs, "standard_name": "eastward_sea_water_velocity"},
            ),
            "vo": xr.Variable(
                ("time", "depth", "latitude", "longitude"),
                indexing.LazilyIndexedArray(arrays[1]),
                {**attrs, "standard_name": "northward_sea_water_velocity"},
            ),
        },
        coords={
            "time": np.datetime64("2024-03-01", "ns") + (hours * 3600e9).astype("timedelta64[ns]"),
            "depth": ("depth", depth, {"units": "m", "positive": "down", "standard_name": "depth"}),
            "latitude": ("latitude", lat, {"units": "degrees_north"}),
            "longitude": ("longitude", lon, {"units": "degrees_east"}),
        },
    )
    current = GriddedCurrent.open(
        ds,
        origin=(LON0, LAT0),
        area=((-500.0, 2500.0), (-1500.0, 1500.0)),
        depth_range_m=(5.0, 20.0),
        time_window=("2024-03-02T06:00", "2024-03-02T10:30"),
    )
    nt, nz, ny, nx = current.geo.shape
    # 3 km x 3 km within a 1/12 deg cell (6.2 km x 9.3 km here) and the nodes beyond; 5-20 m; 06:00-11:00 hourly
    x, y, z = current._grid.x, current._grid.y, current._grid.z
    assert nx <= 3 and ny <= 3 and x[0] <= -500.0 and x[-1] >= 2500.0 and y[0] <= -1500.0 and y[-1] >= 1500.0
    assert -z[-1] <= 5.0 and -z[0] >= 20.0 and nz == int(np.sum((depth >= 5.0) & (depth <= 20.0))) + 2
    assert nt == 6
    assert [a.read for a in arrays] == [nt * nz * ny * nx] * 2  # only those: 1e-7 of the basin
    mx, my = _metres_per_degree(LAT0)
    current.step(t=0.0, dt=3600.0)
    p = np.array([[1000.0, -700.0, -12.0]])
    u, v = _linear(LON0 + p[0, 0] / mx, LAT0 + p[0, 1] / my, 12.0, 31.0)
    np.testing.assert_allclose(current.sample(p)[0, :2], [u, v], atol=2e-4)


def test_bad_files_are_refused_before_reading(tmp_path):
    path = _copernicus(tmp_path / "c.nc")
    with pytest.raises(ValueError, match=r"area x .*lies outside|lies outside the file's"):
        GriddedCurrent.open(path, origin=(LON0, LAT0), area=((50_000.0, 60_000.0), (0.0, 100.0)))
    with pytest.raises(ValueError, match=r"names\['v'\] = 'northward': no such variable"):
        GriddedCurrent.open(path, names={"v": "northward"})
    ds = xr.open_dataset(path)
    ds["uo"].attrs["units"] = "knots"
    with pytest.raises(ValueError, match=r"variable 'uo' has units 'knots': must be m s-1"):
        GriddedCurrent.open(ds)
    ds = xr.open_dataset(path).drop_vars("vo")
    with pytest.raises(ValueError, match=r"no northward velocity \(standard_name northward_sea_water_velocity"):
        GriddedCurrent.open(ds)
    # NEMO on its native grid: nav_lon / nav_lat 2-D over (y, x)
    raw = xr.open_dataset(path)
    nemo = xr.Dataset(
        {
            "vozocrtx": (
                ("time_counter", "y", "x"),
                raw.uo.values[:, 0],
                {"units": "m s-1", "standard_name": "sea_water_x_velocity"},
            ),
            "vomecrty": (
                ("time_counter", "y", "x"),
                raw.vo.values[:, 0],
                {"units": "m s-1", "standard_name": "sea_water_y_velocity"},
            ),
        },
        coords={
            "nav_lon": (
                ("y", "x"),
                np.meshgrid(raw.longitude, raw.latitude)[0],
                {"standard_name": "longitude", "units": "degrees_east"},
            ),
            "nav_lat": (
                ("y", "x"),
                np.meshgrid(raw.longitude, raw.latitude)[1],
                {"standard_name": "latitude", "units": "degrees_north"},
            ),
            "time_counter": raw.time.values,
        },
    )
    with pytest.raises(ValueError, match=r"curvilinear grid \('nav_lon' is 2-D over \('y', 'x'\)\).*regrid it first"):
        GriddedCurrent.open(nemo)
    # metres files keep their own options
    xy = xr.Dataset(
        {"u": (("y", "x"), np.zeros((2, 2)), {"units": "m s-1"}), "v": (("y", "x"), np.zeros((2, 2)), {"units": "m s-1"})},
        coords={"x": ("x", [0.0, 1.0], {"units": "m"}), "y": ("y", [0.0, 1.0], {"units": "m"})},
    )
    xy.to_netcdf(tmp_path / "xy.nc")
    with pytest.raises(ValueError, match=r"origin: .*xy.nc's grid is in metres"):
        GriddedCurrent.open(tmp_path / "xy.nc", origin=(0.0, 0.0))
    with pytest.raises(ValueError, match=r"origin = \(0.0, 95.0\): must be a finite"):
        GriddedCurrent.open(path, origin=(0.0, 95.0))
    all_land = _copernicus(tmp_path / "land.nc", land=lambda lo, la, dd: dd >= 0)
    with pytest.raises(ValueError, match="every node is dry"):
        GriddedCurrent.open(all_land)


def test_the_projection_and_its_error_are_stated(tmp_path):
    # Vincenty's own example (Survey Review 1975; Geoscience Australia): Flinders Peak to Buninyong
    dms = lambda d, m, s: d + m / 60 + s / 3600  # noqa: E731
    s, az = geodesic_inverse(-dms(37, 57, 3.72030), dms(144, 25, 29.52440), -dms(37, 39, 10.15610), dms(143, 55, 35.38390))
    assert s == pytest.approx(54972.271, abs=1e-3) and math.degrees(az) == pytest.approx(dms(306, 52, 5.37), abs=1e-5)
    plane = TangentPlane(LON0, LAT0)
    mx, my = _metres_per_degree(LAT0)
    assert plane.metres_per_deg_lon == pytest.approx(mx, rel=1e-7) and plane.metres_per_deg_lat == pytest.approx(my, rel=1e-7)
    # the error grows as the square of the distance: 4 x from 2.5 km to 5 km
    ang = np.linspace(0.0, 2 * np.pi, 73)
    err = [plane.error_m(*plane.inverse(d * np.cos(ang), d * np.sin(ang))).max() for d in (2500.0, 5000.0)]
    assert err[1] == pytest.approx(4.0 * err[0], rel=0.02) and 0.3 < err[0] < 1.0
    current = GriddedCurrent.open(_copernicus(tmp_path / "c.nc"), origin=(LON0, LAT0), area=((-1500, 1500), (-1100, 1100)))
    geo = current.geo
    # the nodes read reach d = 2-3 km from the origin: d^2 tan(lat0) / (2 R) <= error <= d^2 tan(lat0) / R
    d = math.hypot(max(abs(current._grid.x[[0, -1]])), max(abs(current._grid.y[[0, -1]])))
    bound = d**2 * math.tan(math.radians(LAT0)) / 6.371e6
    assert 0.5 * bound <= geo.projection_error_m <= 1.2 * bound and geo.projection_error_m < 1.0
    text = geo.describe()
    assert "local tangent plane about (-4.75000 E, 48.25000 N) on WGS84" in text
    assert (
        f"its error at the edges of the area read: {geo.projection_error_m:.2f} m" in text
        and "mission time 0 = 2024-03-01T00:00:00" in text
    )


def test_a_mission_flies_in_a_current_read_from_a_copernicus_file(tmp_path):
    # the operational area 0-500 m east, -250-250 m north of the origin, in a turning current of 0.1-0.3 m/s
    turning = lambda lo, la, dd, hh: (0.15 + 0.1 * np.cos(hh / 3.0) + 0.0 * lo, 0.08 * np.sin(hh / 3.0) + 0.0 * la)  # noqa: E731
    path = _copernicus(tmp_path / "cmems.nc", hours=np.arange(0.0, 3.01, 1.0), field=turning)
    current = GriddedCurrent.open(
        path,
        origin=(LON0 - 0.003, LAT0),
        area=((-200.0, 700.0), (-400.0, 400.0)),
        depth_range_m=(0.0, 30.0),
        start="2024-03-01T01:00",
    )
    scn = get_scenario("straight")
    scn = dataclasses.replace(scn, spin_up_s=60.0, allow_short_spin_up=True)
    env = tasks.load("straight", seed=0, flow=current, scenario=scn, time_limit=60.0)
    policy = PlannerPolicy("dual")
    ts = env.reset()
    for _ in range(200):
        ts = env.step(policy(ts))
    # the built-in plume spins up in the current first: its clock is at the spin-up plus the mission time
    assert current.time == pytest.approx(60.0 + float(ts.observation["time"][0]))
    t_h = 1.0 + current.time / 3600.0
    np.testing.assert_allclose(
        env.physics.true_current(), [0.15 + 0.1 * np.cos(t_h / 3.0), 0.08 * np.sin(t_h / 3.0), 0.0], atol=2e-4
    )


def test_a_vehicle_that_starts_on_land_ends_the_mission_with_an_error(tmp_path):
    mx, my = _metres_per_degree(LAT0)
    # land wherever the vehicle starts (500 m east, 250 m south of the origin) and 1.3 km around it
    cape = lambda lo, la, dd: (np.hypot((lo - LON0) * mx - 500.0, (la - LAT0) * my + 250.0) < 1300.0) & (dd >= 0)  # noqa: E731
    current = GriddedCurrent.open(_copernicus(tmp_path / "cape.nc", land=cape), origin=(LON0, LAT0))
    scn = dataclasses.replace(get_scenario("straight"), spin_up_s=0.0, allow_short_spin_up=True)
    env = tasks.load("straight", seed=0, flow=current, scenario=scn, time_limit=10.0)
    with pytest.raises(ValueError, match=r"the point \(500\.0, -250\.0, -10\.0\) m \(-4\.743\d+ E, 48\.247\d+ N\) is on land"):
        env.reset()
