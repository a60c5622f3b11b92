"""The trajectory FMU (``--fmu``) and ``scanpost cosim`` with a servo plant FMU."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from postproc.cli import main
from postproc.errors import InputError
from postproc.offline.fmu import (
    META_FILE,
    MODEL_IDENTIFIER,
    TABLE_FILE,
    TrajectorySamples,
    build_fmu,
    build_trajectory_fmu,
    find_compiler,
    trajectory_c_source,
    trajectory_guid,
    trajectory_meta,
    trajectory_model_description,
    trajectory_table,
)
from postproc.robot.arm import load_robot

from conftest import REPO

PARTS = REPO / "examples" / "parts"
PLANT = REPO / "tests" / "data" / "servo_plant"
RATE = 250.0
SCAN_SPEED = 0.030  # m/s, the default: the Zephyr's 30 Hz × 1 mm line pitch


def _have_compiler() -> bool:
    try:
        find_compiler()
    except InputError:
        return False
    return True


pytestmark = pytest.mark.skipif(not _have_compiler(), reason="no C compiler (cc, gcc, clang or CC) "
                                "to build the FMUs' binaries")


def servo_plant(path: Path, omega: float = 50.0) -> Path:
    """The test plant with natural frequency ``omega`` (its start value and the C default)."""
    md = (PLANT / "modelDescription.xml").read_text()
    c = (PLANT / "servo_plant.c").read_text()
    md2 = md.replace('start="50.0"', f'start="{omega!r}"')
    c2 = c.replace("#define OMEGA_START 50.0", f"#define OMEGA_START {omega!r}")
    assert (md2 != md and c2 != c) or omega == 50.0
    path.write_bytes(build_fmu("servo_plant", md2, {"servo_plant.c": c2}, {}))
    return path


def ramp_samples(v: float = 0.2, q0: float = 0.3, duration: float = 2.0, rate: float = RATE):
    """Joint 1 ramps at ``v`` rad/s from ``q0``; the other joints hold a pose; laser on in the
    second half; the last interval is shorter than the others (as the timing stage's)."""
    t = np.r_[np.arange(int(duration * rate) + 1) / rate, duration + 0.5 / rate]
    q = np.tile([q0, -0.4, 0.9, 0.1, 0.6, -0.2], (len(t), 1))
    q[:, 0] = q0 + v * t
    robot = load_robot("rv-7frl")
    tool = np.eye(4)
    tool[2, 3] = 0.15
    tcp = (robot.fk_fast(q) @ tool)[:, :3, 3]
    return TrajectorySamples(t=t, q=q, scan=t >= duration / 2, tcp=tcp, robot_model="rv-7frl",
                             tool=tool, rate=rate, cycle_time=float(t[-1]))


@pytest.fixture(scope="module")
def ramp(tmp_path_factory):
    samples = ramp_samples()
    path = tmp_path_factory.mktemp("ramp") / "ramp.fmu"
    path.write_bytes(build_trajectory_fmu(samples))
    return samples, path


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plants")
    return {"slow": servo_plant(folder / "slow.fmu", 50.0), "fast": servo_plant(folder / "fast.fmu", 500.0)}


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """The main job on test_surface with --fmu and --trajectory (run once)."""
    folder = tmp_path_factory.mktemp("job")
    fmu, traj = folder / "surface.fmu", folder / "surface.csv"
    code = main([str(PARTS / "test_surface.stl"), "--robot", "melfa", "-q", "-o", str(folder / "P.prg"),
                 "--fmu", str(fmu), "--trajectory", str(traj)])
    assert code == 0
    rows = list(csv.reader(io.StringIO(traj.read_text())))
    data = np.array(rows[1:], dtype=float)
    return fmu, data


def q_of(result) -> np.ndarray:
    return np.stack([result[f"q{j}"] for j in range(1, 7)], 1)


def at_samples(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows of ``times`` that are sample times within 1e-9 s, the matching sample indices)."""
    k = np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)
    on = np.abs(t[k] - times) < 1e-9
    return np.flatnonzero(on), k[on]


def test_trajectory_fmu_validates_and_plays_the_samples(job):
    import fmpy
    from fmpy.validation import validate_fmu

    fmu, data = job
    assert validate_fmu(str(fmu)) == []
    t = data[:, 0]
    with zipfile.ZipFile(fmu) as zf:
        names = zf.namelist()
        meta = json.loads(zf.read(f"resources/{META_FILE}"))
        table = np.loadtxt(io.StringIO(zf.read(f"resources/{TABLE_FILE}").decode()), skiprows=1)
    assert f"binaries/{fmpy.platform}/{MODEL_IDENTIFIER}{fmpy.sharedLibraryExtension}" in names
    assert f"sources/{MODEL_IDENTIFIER}.c" in names
    assert meta["robot_model"] == "rv-7frl" and meta["rate_hz"] == RATE and meta["samples"] == len(t)
    assert meta["cycle_time_s"] == pytest.approx(t[-1], abs=1e-6)
    result = fmpy.simulate_fmu(str(fmu), output_interval=1 / RATE, stop_time=meta["cycle_time_s"])
    rows, k = at_samples(result["time"], table[:, 0])
    assert len(rows) == len(result) and len(k) == len(table)  # every sample time is visited
    q = q_of(result)[rows]
    assert np.abs(q - table[k, 1:7]).max() == 0.0            # exactly the stored samples
    assert np.abs(q - data[k, 1:7]).max() < 1e-9             # = the CSV's (9 decimals)
    assert (result["scan"][rows] == data[k, 7].astype(bool)).all() and result["scan"].any()
    flange = load_robot("rv-7frl").fk_fast(data[k, 1:7])
    tcp = (flange @ np.array(meta["tool"]))[:, :3, 3]
    played = np.stack([result["tcp_x"], result["tcp_y"], result["tcp_z"]], 1)[rows]
    assert np.abs(played - tcp).max() < 1e-8                 # m, FK(q)·tool in the base frame


def test_between_samples_linear_and_the_laser_keeps_the_last_sample(ramp, tmp_path):
    import fmpy

    samples, path = ramp
    # an extracted copy in a folder whose URI needs percent-encoding
    folder = tmp_path / "with space %41"
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    stop = samples.cycle_time + 0.1
    result = fmpy.simulate_fmu(str(folder), output_interval=0.25 / RATE, stop_time=stop)
    t, q = result["time"], q_of(result)
    inside = t < samples.t[-1]
    expected = np.stack([np.interp(t[inside], samples.t, samples.q[:, j]) for j in range(6)], 1)
    assert np.abs(q[inside] - expected).max() < 1e-12
    latest = np.searchsorted(samples.t, t[inside] + 1e-9 * np.maximum(1, t[inside]), side="right") - 1
    assert (result["scan"][inside] == samples.scan[latest]).all()
    off_grid = np.abs(t[inside] * RATE - np.round(t[inside] * RATE)) > 0.1
    assert off_grid.sum() > 100  # the check above covered points between samples
    after = t > samples.t[-1]
    assert after.sum() > 10 and (q[after] == samples.q[-1]).all()  # holds the last sample
    tcp = np.stack([result["tcp_x"], result["tcp_y"], result["tcp_z"]], 1)
    assert (tcp[after] == samples.tcp[-1]).all()


def test_the_same_inputs_give_the_same_bytes(ramp):
    samples, path = ramp
    again = build_trajectory_fmu(samples)  # compiled again
    assert again == path.read_bytes()
    changed = TrajectorySamples(**{**samples.__dict__, "q": samples.q + 1e-12})
    other = build_trajectory_fmu(changed)
    assert other != again
    md = zipfile.ZipFile(io.BytesIO(other)).read("modelDescription.xml").decode()
    assert trajectory_guid(trajectory_table(changed), trajectory_meta(changed)) in md
    assert "generationDateAndTime" not in md


def test_no_compiler_is_a_clear_input_error(cli, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(InputError, match="C compiler CC=.*not found.*compiled at export time"):
        build_trajectory_fmu(ramp_samples(duration=0.1))
    out, fmu = tmp_path / "P.prg", tmp_path / "t.fmu"
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "-o", out, "--fmu", fmu)
    assert run.code == 2 and "C compiler" in run.err and "fmu" in run.err
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "-o", out, "--fmu", fmu)
    assert run.code == 2 and "no C compiler found" in run.err
    assert not out.exists() and not fmu.exists() and os.listdir(tmp_path) == []
    run = cli(PARTS / "test_surface.stl", "--robot", "melfa", "--fmu", tmp_path / "t.zip")
    assert run.code == 2 and "give a .fmu file name" in run.err


def test_a_compile_error_is_an_input_error_with_the_compiler_output():
    with pytest.raises(InputError, match=r"fmu: compiling the FMU's binary failed .*broken\.c"):
        build_fmu("broken", "<x/>", {"broken.c": "int f( {"}, {})


def test_the_player_reports_a_broken_table(tmp_path, cli, plants):
    samples = ramp_samples(duration=0.2)
    table, meta = trajectory_table(samples), trajectory_meta(samples)
    guid = trajectory_guid(table, meta)
    broken = table.rsplit("\n", 3)[0] + "\n"  # two rows short
    path = tmp_path / "broken.fmu"
    path.write_bytes(build_fmu(MODEL_IDENTIFIER, trajectory_model_description(guid, samples),
                               {f"{MODEL_IDENTIFIER}.c": trajectory_c_source(guid)},
                               {TABLE_FILE: broken, META_FILE: meta}))
    run = cli("cosim", path, "--plant", plants["slow"], "--connect", "q1=u1")
    assert run.code == 2 and run.out == ""
    assert "broken.fmu" in run.err and "fewer numbers than it announces" in run.err


CONNECT = ",".join(f"q{j}=u{j}" for j in range(1, 7))


def test_ramp_lag_of_a_critically_damped_servo(ramp, plants, tmp_path):
    from postproc.offline.cosim import cosim_report, cosimulate

    samples, path = ramp
    result = cosimulate(str(path), str(plants["slow"]), connect=dict(p.split("=") for p in CONNECT.split(",")))
    assert result.measured == tuple(f"y{j}" for j in range(1, 7))
    assert np.abs(result.q_meas[0] - samples.q[0]).max() == 0  # the plant starts at the first pose
    err = result.joint_error
    # a ramp of v rad/s through y'' = ω²(u − y) − 2ζω y' lags by 2ζ/ω·v, plus half a step of
    # the inputs held over each step
    omega, zeta, v, h = 50.0, 1.0, 0.2, 1 / RATE
    lag = v * (2 * zeta / omega + h / 2)
    late = result.t > 0.5  # the transient has died out (e^{-ωt})
    assert err[late, 0] == pytest.approx(lag, rel=0.01)
    assert np.abs(err[:, 1:]).max() < 1e-12  # joints at rest stay exactly on their pose
    report = cosim_report(result)
    assert report["joints"][0]["max_error_rad"] == pytest.approx(lag, rel=0.01)
    assert report["joints"][0]["max_error_deg"] == pytest.approx(math.degrees(lag), rel=0.01)
    assert report["scanning_samples"] == int(samples.scan.sum())
    assert 0 < report["tcp_deviation_scanning_max_mm"] <= report["tcp_deviation_max_mm"]
    finer = cosimulate(str(path), str(plants["slow"]), connect={"q1": "u1"}, step=1e-3)
    assert len(finer.t) == 2003 and finer.t[-1] == samples.cycle_time
    assert finer.joint_error[finer.t > 0.5, 0] == pytest.approx(v * (2 * zeta / omega + 0.5e-3), rel=0.01)


def test_samples_are_checked_and_the_plant_validates(plants):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(plants["slow"])) == []
    s = ramp_samples(duration=0.1)
    with pytest.raises(InputError, match="not strictly increasing"):
        TrajectorySamples(**{**s.__dict__, "t": s.t[::-1].copy()})
    with pytest.raises(InputError, match=r"q has shape \(27, 5\)"):
        TrajectorySamples(**{**s.__dict__, "q": s.q[:, :5]})


def test_cosim_cli_on_the_main_jobs_fmu(job, plants, cli, tmp_path):
    fmu, data = job
    reports = {}
    for name, plant in plants.items():
        out = tmp_path / f"{name}.json"
        run = cli("cosim", fmu, "--plant", plant, "--connect", CONNECT, "--report", out)
        assert run.code == 0, run.err
        assert run.out == "" and "scanpost cosim" in run.err and "TCP deviation" in run.err
        reports[name] = json.loads(out.read_text())
    slow, fast = reports["slow"], reports["fast"]
    assert slow["steps"] == len(data) - 1 and slow["step_s"] == pytest.approx(1 / RATE)
    peak = np.abs(data[:, 8:14]).max(axis=0)  # each joint's peak speed, rad/s (the CSV's qd1..qd6)
    for r, omega in ((slow, 50.0), (fast, 500.0)):
        # each joint lags by at most what the servo lags at its peak speed, (2ζ/ω + h)·v, with
        # half as much again for the accelerations
        bound = 1.5 * (2 / omega + 1 / RATE) * peak
        assert all(0 < j["rms_error_rad"] < j["max_error_rad"] < b for j, b in zip(r["joints"], bound))
        assert r["tcp_deviation_scanning_max_mm"] <= r["tcp_deviation_max_mm"]
    # while scanning the TCP runs at the scan speed and lags by (2ζ/ω + h/2)·speed
    for r, omega in ((slow, 50.0), (fast, 500.0)):
        lag_mm = SCAN_SPEED * (2 / omega + 0.5 / RATE) * 1e3
        assert r["tcp_deviation_scanning_rms_mm"] == pytest.approx(lag_mm, rel=0.03)
    assert fast["tcp_deviation_scanning_max_mm"] < slow["tcp_deviation_scanning_max_mm"] / 5
    # off the path, whatever the lag: far less than the lag itself, smaller when faster
    assert 0 < slow["tcp_contour_deviation_scanning_max_mm"] < slow["tcp_deviation_scanning_max_mm"] / 5
    assert fast["tcp_contour_deviation_scanning_max_mm"] < slow["tcp_contour_deviation_scanning_max_mm"]
    assert fast["joints"][1]["max_error_rad"] < slow["joints"][1]["max_error_rad"]

    limit = tmp_path / "limit.json"
    run = cli("cosim", fmu, "--plant", plants["slow"], "--connect", CONNECT, "--report", limit,
              "--max-tcp-deviation", "1.0")
    assert run.code == 1 and "more than --max-tcp-deviation 1 mm" in run.err
    assert json.loads(limit.read_text())["passed"] is False  # the report is still written
    run = cli("cosim", fmu, "--plant", plants["fast"], "--connect", CONNECT, "-q", "--max-tcp-deviation", "1.0")
    assert run.code == 0 and run.out == "" and run.err == ""
    # the slow plant lags 1.26 mm but stays on the path: the contour limit passes where the
    # same-instant one fails
    contour = slow["tcp_contour_deviation_scanning_max_mm"]
    run = cli("cosim", fmu, "--plant", plants["slow"], "--connect", CONNECT, "-q",
              "--max-contour-deviation", f"{2 * contour:.4f}")
    assert run.code == 0, run.err
    run = cli("cosim", fmu, "--plant", plants["slow"], "--connect", CONNECT, "-q",
              "--max-contour-deviation", f"{contour / 2:.6f}")
    assert run.code == 1 and "strays up to" in run.err and "--max-contour-deviation" in run.err


def test_cosim_bad_inputs_exit_2_and_name_the_file(ramp, plants, cli, tmp_path):
    _, traj = ramp
    text = tmp_path / "plant.fmu"
    text.write_text("not an FMU\n")
    run = cli("cosim", traj, "--plant", text)
    assert run.code == 2 and "plant.fmu" in run.err and "not a zip file" in run.err
    run = cli("cosim", traj, "--plant", tmp_path / "missing.fmu")
    assert run.code == 2 and "missing.fmu" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"])  # no equal names: u1.. vs q1..
    assert run.code == 2 and "slow.fmu" in run.err and "--connect" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q1=nope")
    assert run.code == 2 and "slow.fmu" in run.err and "no input 'nope'" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q9=u1")
    assert run.code == 2 and "ramp.fmu" in run.err and "no output 'q9'" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q1=u1", "--report", tmp_path / "r.txt")
    assert run.code == 2 and "give a .json file name" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q1=u1")
    assert run.code == 0 and "u2, u3, u4, u5, u6 are not connected" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q1=u1", "--measured", "y1,y2")
    assert run.code == 2 and "not 6" in run.err
    run = cli("cosim", traj, "--plant", plants["slow"], "--connect", "q1=u1", "--measured", "y1,y2,y3,y4,y5,u6")
    assert run.code == 2 and "no Real output 'u6'" in run.err
    run = cli("cosim", plants["slow"], "--plant", plants["slow"])  # not a trajectory FMU
    assert run.code == 2 and "not a scanpost trajectory FMU" in run.err
    # an FMI 3.0 plant
    fmi3 = tmp_path / "fmi3.fmu"
    with zipfile.ZipFile(plants["slow"]) as src, zipfile.ZipFile(fmi3, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'fmiVersion="2.0"', b'fmiVersion="3.0"')
            dst.writestr(item, data)
    run = cli("cosim", traj, "--plant", fmi3, "--connect", "q1=u1")
    assert run.code == 2 and "fmi3.fmu" in run.err and "FMI 2.0" in run.err
    assert run.out == ""


def test_cosim_without_a_binary_for_this_platform(ramp, cli, tmp_path):
    _, traj = ramp
    source_only = tmp_path / "source_only.fmu"
    with zipfile.ZipFile(traj) as src, zipfile.ZipFile(source_only, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    run = cli("cosim", source_only, "--plant", traj)
    assert run.code == 2 and "source_only.fmu" in run.err and "no binary for this platform" in run.err
