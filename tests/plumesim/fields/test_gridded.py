"""Fields read from files (plumesim.fields.gridded): the numba kernel against NumPy, CF checks, the round trip, a mission."""

import dataclasses
import re

import numpy as np
import pytest

xr = pytest.importorskip("xarray")

import tasks  # noqa: E402
from plumesim.fields._gridded_kernels import interpolate, interpolate_reference  # noqa: E402
from plumesim.fields.gridded import GriddedCurrent, GriddedPlume, export_fields  # noqa: E402
from plumesim.mission.policy import PlannerPolicy  # noqa: E402
from plumesim.mission.registry import get_scenario  # noqa: E402
from plumesim.mission.scenario_files import export_scenario  # noqa: E402


def _axes(rng):
    x = np.cumsum(rng.uniform(1.0, 5.0, 6))
    y = np.cumsum(rng.uniform(1.0, 5.0, 5)) - 10.0
    z = -np.cumsum(rng.uniform(0.5, 2.0, 3))[::-1]
    return x, y, z


@pytest.mark.parametrize("outside_zero", [False, True])
@pytest.mark.parametrize("tw", [0.0, 0.37, 1.0])
@pytest.mark.parametrize("single", [None, "z", "x"])
def test_kernel_matches_the_numpy_reference(rng, outside_zero, tw, single):
    x, y, z = _axes(rng)
    if single == "z":
        z = z[:1]
    if single == "x":
        x = x[:1]
    data = rng.normal(size=(3, 4, len(z), len(y), len(x)))
    lo = np.array([x[0], y[0], z[0]]) - 3.0
    hi = np.array([x[-1], y[-1], z[-1]]) + 3.0
    pts = rng.uniform(lo, hi, size=(500, 3))
    pts[:5] = np.c_[x[:1].repeat(5), y[:5], np.resize(z, 5)]  # nodes and edges exactly
    out = np.empty((len(pts), 3))
    interpolate(data, x, y, z, 1, 2, tw, pts, outside_zero, out)
    np.testing.assert_allclose(out, interpolate_reference(data, x, y, z, 1, 2, tw, pts, outside_zero), rtol=1e-12, atol=1e-12)
    if outside_zero:
        outside = np.zeros(len(pts), dtype=bool)
        for k, a in enumerate((x, y, z)):
            if len(a) > 1:
                outside |= (pts[:, k] < a[0]) | (pts[:, k] > a[-1])
        assert outside.any() and np.all(out[outside] == 0.0) and np.any(out[~outside] != 0.0)


def test_a_linear_field_is_reproduced_exactly(rng):
    x, y, z = _axes(rng)
    t = np.array([0.0, 10.0, 30.0])
    tt, zz, yy, xx = np.meshgrid(t, z, y, x, indexing="ij")
    plume = GriddedPlume(10.0 + 0.1 * xx - 0.2 * yy + 0.3 * zz + 0.01 * tt, x, y, z, t)  # > 0 everywhere
    plume.reset(np.random.default_rng(0))
    plume.step(t=0.0, dt=17.0)
    p = rng.uniform([x[0], y[0], z[0]], [x[-1], y[-1], z[-1]], size=(100, 3))
    np.testing.assert_allclose(plume.sample(p), 10.0 + 0.1 * p[:, 0] - 0.2 * p[:, 1] + 0.3 * p[:, 2] + 0.17, rtol=1e-12)
    # past the last frame: held, looped, or refused
    plume.step(t=0.0, dt=45.0)
    np.testing.assert_allclose(plume.sample(p), 10.0 + 0.1 * p[:, 0] - 0.2 * p[:, 1] + 0.3 * p[:, 2] + 0.30, rtol=1e-12)
    looped = GriddedPlume(1.0 + 0.01 * tt, x, y, z, t, outside_time="loop")
    looped.step(t=0.0, dt=45.0)
    np.testing.assert_allclose(looped.sample(p), 1.15)
    strict = GriddedPlume(1.0 + 0.01 * tt, x, y, z, t, outside_time="error")
    strict.step(t=0.0, dt=45.0)
    with pytest.raises(ValueError, match=r"time 45 s is outside the file's \[0, 30\] s"):
        strict.sample(p)
    # start_time_s shifts the movie
    shifted = GriddedPlume(1.0 + 0.01 * tt, x, y, z, t, start_time_s=20.0)
    np.testing.assert_allclose(shifted.sample(p), 1.2)


def _dataset(**overrides):
    x = np.arange(0.0, 50.0, 10.0)
    y = np.arange(-20.0, 21.0, 10.0)
    t = np.array([0.0, 60.0])
    c = np.ones((2, len(y), len(x)))
    ds = xr.Dataset(
        {"c": (("time", "y", "x"), c, {"units": "g m-3"}),
         "u": (("time", "y", "x"), 0.3 * c, {"units": "m s-1"}),
         "v": (("time", "y", "x"), 0.1 * c, {"units": "m/s"})},
        coords={"x": ("x", x, {"units": "m"}), "y": ("y", y, {"units": "metres"}), "time": ("time", t, {"units": "seconds since 2020-01-01"})},
    )  # fmt: skip
    for name, attrs in overrides.items():
        ds[name].attrs.update(attrs)
        for k, v in list(ds[name].attrs.items()):
            if v is None:
                del ds[name].attrs[k]
    return ds


@pytest.mark.parametrize(
    "changes, variable, message",
    [
        ({"x": {"units": None}}, "c", "coordinate x has no units attribute: must be m"),
        ({"y": {"units": "km"}}, "c", "coordinate y has units 'km': must be m"),
        ({"time": {"units": "days"}}, "c", "coordinate time has units 'days': must be s"),
        ({"c": {"units": "ppm"}}, "c", "variable 'c' has units 'ppm': must be g m-3"),
        ({"c": {"units": None}}, "c", "variable 'c' has no units attribute"),
        ({"u": {"units": "knots"}}, "u", "variable 'u' has units 'knots': must be m s-1"),
    ],
)
def test_units_are_checked(tmp_path, changes, variable, message):
    path = tmp_path / "f.nc"
    _dataset(**changes).to_netcdf(path)
    opener = GriddedPlume.open if variable == "c" else GriddedCurrent.open
    with pytest.raises(ValueError, match=message):
        opener(path)


def test_bad_files_get_clear_errors(tmp_path):
    ds = _dataset()
    ds["c"] = ds["c"].rename({"x": "lon"}).assign_coords(lon=("lon", np.arange(5.0), {"units": "degrees_east"}))
    ds.to_netcdf(tmp_path / "lon.nc")
    with pytest.raises(ValueError, match="dimension 'lon', none of x, y, z, time.*project them to metres"):
        GriddedPlume.open(tmp_path / "lon.nc")
    ds = _dataset()
    ds["c"][0, 0, 0] = np.nan
    ds.to_netcdf(tmp_path / "nan.nc")
    with pytest.raises(ValueError, match=r"c: 1 value\(s\) are not finite"):
        GriddedPlume.open(tmp_path / "nan.nc")
    _dataset().drop_vars("c").to_netcdf(tmp_path / "noc.nc")
    with pytest.raises(ValueError, match="no concentration variable 'c' .*found 'u', 'v'"):
        GriddedPlume.open(tmp_path / "noc.nc")
    _dataset().drop_vars("v").to_netcdf(tmp_path / "nov.nc")
    with pytest.raises(ValueError, match="no current component 'v'"):
        GriddedCurrent.open(tmp_path / "nov.nc")
    with pytest.raises(FileNotFoundError, match="missing.nc"):
        GriddedPlume.open(tmp_path / "missing.nc")
    with pytest.raises(ValueError, match="outside_time = 'wrap'"):
        GriddedPlume.open(tmp_path / "nan.nc", outside_time="wrap")


def test_cf_conversions(tmp_path):
    ds = _dataset(c={"units": "kg m-3"})
    ds = ds.expand_dims(depth=[12.0, 8.0]).transpose("time", "depth", "y", "x")
    ds["depth"].attrs.update({"units": "m", "positive": "down", "axis": "Z"})
    ds = ds.rename({"x": "easting"})
    ds["easting"].attrs["standard_name"] = "projection_x_coordinate"
    ds = ds.rename({"u": "cur_e"})
    ds["cur_e"].attrs["standard_name"] = "eastward_sea_water_velocity"
    ds["time"].attrs["units"] = "minutes"
    ds.to_netcdf(tmp_path / "cf.nc")
    plume = GriddedPlume.open(tmp_path / "cf.nc")
    assert plume.grid_bounds == {"x": (0.0, 40.0), "y": (-20.0, 20.0), "z": (-12.0, -8.0), "time": (0.0, 3600.0)}
    np.testing.assert_allclose(plume.sample([[10.0, 0.0, -10.0], [10.0, 0.0, -13.0]]), [1000.0, 0.0])  # kg -> g; below: none
    flow = GriddedCurrent.open(tmp_path / "cf.nc")
    np.testing.assert_allclose(flow.sample([[10.0, 0.0, -10.0], [999.0, 0.0, -50.0]]), [[0.3, 0.1, 0.0]] * 2)  # edge held


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A small export of the dynamic scenario (60 s spin-up) and the numbers it was made of, sampled independently."""
    scn = dataclasses.replace(get_scenario("dynamic"), spin_up_s=60.0, allow_short_spin_up=True)
    x, y, z = np.arange(0.0, 101.0, 10.0), np.arange(-20.0, 21.0, 5.0), np.array([-11.0, -10.0])
    times = np.arange(0.0, 10.1, 2.5)
    folder = tmp_path_factory.mktemp("export")
    nc = export_scenario(folder / "dyn.nc", scn, 3, x=x, y=y, z=z, duration_s=10.0, interval_s=2.5, dtype=np.float64)
    zarr = export_scenario(folder / "dyn.zarr", scn, 3, x=x, y=y, z=z, duration_s=10.0, interval_s=2.5, dtype=np.float64)
    # the same plume, stepped as the mission host steps it, sampled at the nodes
    plume = scn.build_plume(3)
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    nodes = np.c_[xx.ravel(), yy.ravel(), zz.ravel()]
    c, uvw, clock = [], [], 0.0
    for k, t in enumerate(times):
        while clock < t - 1e-9:
            plume.step(t=clock, dt=0.5)
            clock += 0.5
        c.append(plume.sample(nodes))
        uvw.append(plume.flow.sample(nodes))
    return nc, zarr, nodes, times, np.array(c), np.array(uvw)


@pytest.mark.parametrize("kind", ["nc", "zarr"])
def test_round_trip_of_a_built_in_plume(exported, kind):
    nc, zarr, nodes, times, c, uvw = exported
    path = nc if kind == "nc" else zarr
    plume, flow = GriddedPlume.open(path), GriddedCurrent.open(path)
    assert c.max() > 0.01 and np.count_nonzero(c) > 50  # the export holds a plume
    assert np.ptp(uvw[:, :, 1]) > 1e-3  # and a current that varies
    plume.reset(np.random.default_rng(0))
    flow.reset(np.random.default_rng(0))
    for k, t in enumerate(times):
        plume.step(t=0.0, dt=t)
        flow.step(t=0.0, dt=t)
        np.testing.assert_array_equal(plume.sample(nodes), c[k])
        np.testing.assert_array_equal(flow.sample(nodes), uvw[k])
    # between frames: linear in time
    plume.step(t=0.0, dt=3.5)
    np.testing.assert_allclose(plume.sample(nodes), 0.6 * c[1] + 0.4 * c[2], rtol=1e-12, atol=1e-15)


def test_export_checks_its_arguments(tmp_path):
    scn = get_scenario("straight")
    with pytest.raises(ValueError, match="must end in .nc"):
        export_fields(tmp_path / "f.txt", None, object(), x=[0, 1], y=[0, 1], times_s=[0])
    with pytest.raises(ValueError, match="times_s = .*strictly increasing"):
        export_fields(tmp_path / "f.nc", None, object(), x=[0, 1], y=[0, 1], times_s=[1, 0])
    with pytest.raises(TypeError, match="plume = None: must implement the field protocol"):
        export_fields(tmp_path / "f.nc", None, object(), x=[0, 1], y=[0, 1], times_s=[0])
    with pytest.raises(ValueError, match="duration_s = -1"):
        export_scenario(tmp_path / "f.nc", scn, 0, duration_s=-1)
    assert list(tmp_path.iterdir()) == []


def _quiet(name="straight"):
    scn = get_scenario(name)
    return dataclasses.replace(
        scn, spin_up_s=0.0, allow_short_spin_up=True, chem_sensor=dataclasses.replace(scn.chem_sensor, noise_std_gpm3=0.0)
    )


def test_a_mission_flies_in_a_file_plume_and_current(tmp_path):
    # Someone else's movie: a blob of tracer drifting across the vehicle's start, and a uniform current.
    x, y, t = np.arange(380.0, 521.0, 4.0), np.arange(-280.0, -179.0, 4.0), np.arange(0.0, 61.0, 10.0)
    tt, yy, xx = np.meshgrid(t, y, x, indexing="ij")
    c = 0.02 * np.exp(-((xx - 495.0 + 0.2 * tt) ** 2 + (yy + 225.0) ** 2) / (2 * 15.0**2))
    ds = xr.Dataset(
        {"c": (("time", "y", "x"), c, {"units": "kg m-3"}),
         "u": (("time", "y", "x"), np.full_like(c, 0.3), {"units": "m s-1"}),
         "v": (("time", "y", "x"), np.full_like(c, -0.1), {"units": "m s-1"})},
        coords={"x": ("x", x, {"units": "m"}), "y": ("y", y, {"units": "m"}), "time": ("time", t, {"units": "s"})},
    )  # fmt: skip
    ds.to_zarr(tmp_path / "movie.zarr")
    plume, flow = GriddedPlume.open(tmp_path / "movie.zarr"), GriddedCurrent.open(tmp_path / "movie.zarr")
    env = tasks.load("straight", seed=0, plume=plume, flow=flow, scenario=_quiet())
    policy = PlannerPolicy("dual")
    ts = env.reset()
    readings = []
    for _ in range(300):
        ts = env.step(policy(ts))
        truth = plume.sample(env.physics.chem_positions())
        reading = np.r_[ts.observation["chem_left"], ts.observation["chem_right"]]
        np.testing.assert_array_equal(reading, truth)  # noiseless sensors read the file's field
        readings.append(reading)
        if ts.last():
            break
    readings = np.array(readings)
    assert len(readings) == 300 and readings.max() > 1.0  # kg m-3 read as g m-3: 1000 x
    assert np.count_nonzero(readings[:, 0] > env.task.scenario.chem_sensor.threshold_gpm3) > 10
    np.testing.assert_allclose(env.physics.true_current(), [0.3, -0.1, 0.0])
    assert plume.time == pytest.approx(30.0)


def test_what_a_file_cannot_mean_is_refused_at_open(tmp_path):
    ds = _dataset()
    ds["c"][1, 2, 3] = -0.5
    ds.to_netcdf(tmp_path / "neg.nc")
    with pytest.raises(ValueError, match=r"neg.nc:c: 1 concentration\(s\) are negative \(down to -0.5 g m-3\)"):
        GriddedPlume.open(tmp_path / "neg.nc")
    GriddedCurrent.open(tmp_path / "neg.nc")  # the current of that file is fine
    # a depth axis whose depths are negative puts the field above the surface
    up = _dataset().expand_dims(depth=[-2.0, 5.0]).transpose("time", "depth", "y", "x")
    up["depth"].attrs.update({"units": "m", "positive": "down", "axis": "Z"})
    up.to_netcdf(tmp_path / "up.nc")
    for opener in (GriddedPlume.open, GriddedCurrent.open):
        with pytest.raises(ValueError, match="coordinate z reaches 2 m, above the surface"):
            opener(tmp_path / "up.nc")
    # a current of 100 m/s is refused at open, not at the first sample; a faster bound takes it
    fast = _dataset()
    fast["u"][0, 0, 0] = 100.0
    fast.to_netcdf(tmp_path / "fast.nc")
    with pytest.raises(ValueError, match=r"a current of 100 m/s: must be at most max_speed_mps = 10 m/s"):
        GriddedCurrent.open(tmp_path / "fast.nc")
    assert GriddedCurrent.open(tmp_path / "fast.nc", max_speed_mps=200.0).sample([[0.0, -20.0, -1.0]])[0, 0] == 100.0


def test_the_default_speed_bound_is_the_tasks():
    from plumesim.fields.gridded import MAX_SPEED_MPS
    from plumesim.mission.scenarios import MAX_CURRENT_MPS

    assert MAX_SPEED_MPS == MAX_CURRENT_MPS


def test_a_file_declaring_gigabytes_is_refused_before_it_is_read(tmp_path):
    import zarr

    from plumesim.fields.gridded import MAX_GRID_BYTES

    n = 3000  # 2 x 3000 x 3000 x 3000 float64 = 432 GB declared; the store holds only its fill value
    store = tmp_path / "big.zarr"
    root = zarr.open_group(store, mode="w")
    for name, size, units in (("time", 2, "s"), ("z", n, "m"), ("y", n, "m"), ("x", n, "m")):
        axis = root.create_array(name, shape=(size,), dtype="f8", dimension_names=(name,))
        axis[:] = np.arange(size, dtype=float) - (size if name == "z" else 0)
        axis.attrs["units"] = units
    c = root.create_array("c", shape=(2, n, n, n), chunks=(1, 100, 100, 100), dtype="f8", fill_value=0.0,
                          dimension_names=("time", "z", "y", "x"))  # fmt: skip
    c.attrs["units"] = "g m-3"
    zarr.consolidate_metadata(store)
    assert sum(f.stat().st_size for f in store.rglob("*") if f.is_file()) < 1e6  # the file is small
    with pytest.raises(ValueError, match=rf"variable 'c' declares {2 * n**3} values .* at most {MAX_GRID_BYTES // 2**30} GiB"):
        GriddedPlume.open(store)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda tmp: (tmp / "text.nc").write_text("not a NetCDF file\n") and tmp / "text.nc",
            "text.nc: not a NetCDF file xarray can read",
        ),
        (lambda tmp: (tmp / "empty.nc").write_bytes(b"") or tmp / "empty.nc", "empty.nc: not a NetCDF file xarray can read"),
        (lambda tmp: (tmp / "empty").mkdir() or tmp / "empty", "empty: not a Zarr store xarray can read (GroupNotFoundError"),
    ],
    ids=["text", "empty-file", "empty-folder"],
)
def test_a_file_xarray_cannot_read_is_named(tmp_path, make, message):
    path = make(tmp_path)
    for opener in (GriddedPlume.open, GriddedCurrent.open):
        with pytest.raises(ValueError, match=re.escape(f"{path}".rsplit("/", 1)[0]) + ".*" + re.escape(message)):
            opener(path)
