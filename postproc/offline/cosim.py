"""Co-simulation of a scanpost trajectory FMU with a plant FMU (both FMI 2.0 Co-Simulation).

A fixed-step master: at each communication point the trajectory FMU's outputs are set on
the plant's inputs (held over the step), then both FMUs step. Before the plant's
initialization mode ends its inputs get the trajectory's initial outputs, so a plant may
start at the first pose. The measured joints (six Real plant outputs) are compared with the
commanded q1..q6, and their forward kinematics (robot model and tool from the trajectory
FMU's ``resources/scanpost.json``) with the commanded TCP.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import zipfile
from ctypes import byref
from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np

from ..errors import InputError
from ..planning.metrics import densify
from ..robot.arm import load_robot
from .fmu import META_FILE, SCAN_OUTPUT

# fmpy and scipy are imported where used: heavy to load, and `import postproc` stays fast

log = logging.getLogger("scanpost")

COMMANDED = tuple(f"q{j}" for j in range(1, 7))
TCP = ("tcp_x", "tcp_y", "tcp_z")


@dataclass(frozen=True)
class CosimResult:
    """The recorded co-simulation, one row per communication point.

    t: (K,) s. q_cmd, q_meas: (K, 6) rad, commanded (trajectory q1..q6) and measured (plant).
    scan: (K,) bool, laser on. tcp_cmd: (K, 3) m, the trajectory's TCP; tcp_meas: (K, 3) m,
    FK(q_meas)·tool; both in the robot base frame. step: s. connections: trajectory output →
    plant input. measured: the plant outputs read as joints 1..6. robot_model: name.
    """

    t: np.ndarray
    q_cmd: np.ndarray
    q_meas: np.ndarray
    scan: np.ndarray
    tcp_cmd: np.ndarray
    tcp_meas: np.ndarray
    step: float
    connections: dict
    measured: tuple
    robot_model: str

    @property
    def joint_error(self) -> np.ndarray:
        """(K, 6) q_cmd − q_meas, rad."""
        return self.q_cmd - self.q_meas

    @property
    def tcp_deviation(self) -> np.ndarray:
        """(K,) |tcp_meas − tcp_cmd|, m: at the same instant, so it includes the lag."""
        return np.linalg.norm(self.tcp_meas - self.tcp_cmd, axis=1)

    @property
    def contour_deviation(self) -> np.ndarray:
        """(S,) distance of the measured TCP at each scanning sample from the commanded
        path of its scan (tcp_cmd over the scanning block and half a second on either side,
        run-in and run-out, as a polyline sampled every 0.01 mm), m: the deviation from the
        path whatever the lag."""
        from scipy.spatial import cKDTree

        on = np.flatnonzero(self.scan)
        if len(on) == 0:
            return np.zeros(0)
        margin = int(math.ceil(0.5 / self.step))
        out = np.zeros(len(on))
        done = 0
        for block in np.split(on, np.flatnonzero(np.diff(on) > 1) + 1):
            rows = np.arange(max(0, block[0] - margin), min(len(self.t), block[-1] + margin + 1))
            dense, _ = densify(self.tcp_cmd[rows], 1e-5)
            out[done:done + len(block)], _ = cKDTree(dense).query(self.tcp_meas[block])
            done += len(block)
        return out


@dataclass(frozen=True)
class _Unit:
    """One opened FMU: its file, model description, variables by name and scanpost meta."""

    file: str
    description: object
    variables: dict


#: the most communication steps a co-simulation takes (memory: about 200 bytes each)
MAX_STEPS = 2_000_000

def open_fmu(path: str, role: str) -> _Unit:
    """Read and check an FMI 2.0 Co-Simulation FMU with a binary for this platform."""
    import fmpy
    from fmpy.model_description import read_model_description

    if not os.path.isfile(path):
        raise InputError(f"the {role} FMU does not exist", file=path, stage="cosim")
    if not zipfile.is_zipfile(path):
        raise InputError(f"the {role} FMU is not a zip file (an .fmu is one)", file=path, stage="cosim")
    try:  # the version first: fmpy reads each version's XML differently
        with zipfile.ZipFile(path) as zf, zf.open("modelDescription.xml") as fh:
            version = next(ElementTree.iterparse(fh, events=("start",)))[1].get("fmiVersion")
        md = read_model_description(path, validate=False) if version == "2.0" else None
    except Exception as exc:  # zipfile, ElementTree and fmpy raise many kinds for a broken XML
        raise InputError(f"the {role} FMU has no readable modelDescription.xml ({exc})", file=path,
                         stage="cosim") from exc
    if md is None:
        raise InputError(f"the {role} FMU is FMI {version}; scanpost cosim runs FMI 2.0 "
                         "Co-Simulation FMUs", file=path, stage="cosim")
    if md.coSimulation is None:
        raise InputError(f"the {role} FMU is not a Co-Simulation FMU (Model Exchange only)", file=path,
                         stage="cosim")
    if fmpy.platform not in fmpy.supported_platforms(path):
        raise InputError(f"the {role} FMU has no binary for this platform ({fmpy.platform})", file=path,
                         stage="cosim")
    return _Unit(path, md, {v.name: v for v in md.modelVariables})


def read_meta(path: str) -> dict:
    """``resources/scanpost.json`` of a scanpost trajectory FMU: robot_model, tool (4×4, m),
    rate_hz, cycle_time_s."""
    try:
        with zipfile.ZipFile(path) as zf:
            meta = json.loads(zf.read(f"resources/{META_FILE}").decode("utf-8"))
        tool = np.asarray(meta["tool"], float)
        rate, cycle = float(meta["rate_hz"]), float(meta["cycle_time_s"])
        model = str(meta["robot_model"])
    except (KeyError, ValueError, TypeError, zipfile.BadZipFile) as exc:
        raise InputError(f"not a scanpost trajectory FMU: resources/{META_FILE} is missing or "
                         f"incomplete ({exc})", file=path, stage="cosim") from exc
    if tool.shape != (4, 4) or not np.isfinite(tool).all() or not (rate > 0) or not (cycle >= 0):
        raise InputError(f"resources/{META_FILE} has a bad tool, rate or cycle time", file=path,
                         stage="cosim")
    return {"robot_model": model, "tool": tool, "rate_hz": rate, "cycle_time_s": cycle}


def plan_connections(traj: _Unit, plant: _Unit, connect: dict[str, str] | None,
                     measured: list[str] | None) -> tuple[dict[str, str], tuple[str, ...]]:
    """Trajectory output → plant input (by equal name unless ``connect`` is given) and the six
    plant outputs read as the measured joints (``measured``, else q1..q6 or y1..y6)."""
    outputs = {n for n, v in traj.variables.items() if v.causality == "output"}
    for name in (*COMMANDED, *TCP, SCAN_OUTPUT[0]):
        if name not in outputs:
            raise InputError(f"not a scanpost trajectory FMU: it has no output {name!r}", file=traj.file,
                             stage="cosim")
    inputs = {n for n, v in plant.variables.items() if v.causality == "input"}
    if connect is None:
        connect = {n: n for n in sorted(outputs & inputs)}
        if not connect:
            raise InputError("no plant input has the name of a trajectory output (q1..q6, scan, "
                             "tcp_x..tcp_z); give --connect q1=INPUT,...", file=plant.file, stage="cosim")
    for src, dst in connect.items():
        if src not in outputs:
            raise InputError(f"the trajectory has no output {src!r} (it has "
                             f"{', '.join(sorted(outputs))})", file=traj.file, stage="cosim")
        if dst not in inputs:
            raise InputError(f"the plant has no input {dst!r} (it has "
                             f"{', '.join(sorted(inputs)) or 'none'})", file=plant.file, stage="cosim")
        if traj.variables[src].type != plant.variables[dst].type:
            raise InputError(f"cannot connect {src} ({traj.variables[src].type}) to {dst} "
                             f"({plant.variables[dst].type})", file=plant.file, stage="cosim")
    if len(set(connect.values())) != len(connect):
        raise InputError("two trajectory outputs are connected to the same plant input",
                         file=plant.file, stage="cosim")
    loose = sorted(inputs - set(connect.values()))
    if loose:
        log.warning("the plant inputs %s are not connected and keep their start values", ", ".join(loose))
    real_outputs = {n for n, v in plant.variables.items() if v.causality == "output" and v.type == "Real"}
    if measured is None:
        for names in (COMMANDED, tuple(f"y{j}" for j in range(1, 7))):
            if set(names) <= real_outputs:
                measured = list(names)
                break
        else:
            raise InputError("the plant has no Real outputs q1..q6 or y1..y6; give --measured with "
                             "the six plant outputs of the joints", file=plant.file, stage="cosim")
    if len(measured) != 6:
        raise InputError(f"--measured names {len(measured)} outputs, not 6", stage="cosim")
    for name in measured:
        if name not in real_outputs:
            raise InputError(f"the plant has no Real output {name!r}", file=plant.file, stage="cosim")
    return dict(connect), tuple(measured)


#: messages of the FMUs instantiated here, by their componentEnvironment id
_SINKS: dict[int, list[str]] = {}
_LOGGER: list = []  # the one ctypes logger, created once and never freed (see _callbacks)


def _callbacks(sink: list[str]):
    """FMI 2 callbacks whose log messages go to ``sink`` instead of stdout.

    fmpy formats the variadic messages in a native proxy that keeps a single, process-wide
    target; so all FMUs share one permanent Python logger, which files each message by the
    componentEnvironment of its instance and passes the others on to fmpy's default printer.
    """
    import fmpy
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        printLogMessage,
    )
    from fmpy.logging import addLoggerProxy

    if not _LOGGER:
        def logger(env, instance, status, category, message) -> None:
            target = _SINKS.get(env or 0)
            if target is None:
                printLogMessage(env, instance, status, category, message)
            else:
                target.append(message.decode("utf-8", "replace"))

        _LOGGER.append(fmi2CallbackLoggerTYPE(logger))
    key = max(_SINKS, default=0) + 1
    _SINKS[key] = sink
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER[0]
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    callbacks.componentEnvironment = key
    addLoggerProxy(byref(callbacks))
    return key, callbacks


class _Slave:
    """An instantiated FMU2 slave whose log messages are collected (not printed)."""

    def __init__(self, unit: _Unit, name: str) -> None:
        import fmpy
        from fmpy.fmi2 import FMU2Slave

        self.unit = unit
        self.messages: list[str] = []
        self.dir = fmpy.extract(unit.file)
        md = unit.description
        self._key, self._callbacks = _callbacks(self.messages)  # kept alive with the instance
        self.fmu = None
        try:
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        except Exception as exc:  # the shared library does not load
            self.close()
            raise self.error("binary cannot be loaded", exc) from exc
        try:
            fmu.instantiate(callbacks=self._callbacks)
        except Exception as exc:
            fmu.freeLibrary()
            self.close()
            raise self.error("cannot be instantiated", exc) from exc
        self.fmu = fmu

    def vr(self, names) -> list[int]:
        return [self.unit.variables[n].valueReference for n in names]

    def error(self, what: str, exc: Exception) -> InputError:
        said = "; ".join(self.messages[-3:])
        return InputError(f"the FMU {what} ({exc}{': ' + said if said else ''})", file=self.unit.file,
                          stage="cosim")

    def call(self, what: str, fn):
        try:
            return fn()
        except Exception as exc:  # fmpy raises FMICallException (or OSError for the library)
            raise self.error(f"failed in {what}", exc) from exc

    def close(self) -> None:
        if self.fmu is not None:
            try:
                self.fmu.terminate()
            except Exception:  # a failed FMU may refuse; free it anyway
                pass
            self.fmu.freeInstance()
            self.fmu = None
        _SINKS.pop(self._key, None)
        shutil.rmtree(self.dir, ignore_errors=True)


def cosimulate(trajectory_fmu: str, plant_fmu: str, connect: dict[str, str] | None = None,
               measured: list[str] | None = None, step: float | None = None) -> CosimResult:
    """Run the trajectory FMU against the plant FMU with a fixed step (default: the
    trajectory's sample period) from 0 to its cycle time; see :class:`CosimResult`."""
    traj = open_fmu(trajectory_fmu, "trajectory")
    meta = read_meta(trajectory_fmu)
    plant = open_fmu(plant_fmu, "plant")
    connections, meas_names = plan_connections(traj, plant, connect, measured)
    robot = load_robot(meta["robot_model"])
    step = 1.0 / meta["rate_hz"] if step is None else float(step)
    if not (step > 0 and math.isfinite(step)):
        raise InputError(f"the step must be positive, not {step:g} s", stage="cosim")
    stop = meta["cycle_time_s"]
    n = max(1, int(math.ceil(stop / step - 1e-9)))
    if n > MAX_STEPS:
        raise InputError(f"{n} steps of {step:g} s over {stop:g} s is more than {MAX_STEPS}: give a "
                         "larger --step", stage="cosim")
    times = np.minimum(np.arange(n + 1) * step, stop)

    names = {"Real": [s for s, d in connections.items() if plant.variables[d].type == "Real"],
             "Boolean": [s for s, d in connections.items() if plant.variables[d].type == "Boolean"]}
    cmd_names = [*COMMANDED, *TCP]
    a = b = None
    try:
        a = _Slave(traj, "trajectory")
        b = _Slave(plant, "plant")
        vr_cmd, vr_scan = a.vr(cmd_names), a.vr([SCAN_OUTPUT[0]])
        vr_meas = b.vr(meas_names)
        src = {k: (a.vr(v), b.vr([connections[s] for s in v])) for k, v in names.items()}
        cmd = np.empty((n + 1, len(cmd_names)))
        scan = np.empty(n + 1, bool)
        q_meas = np.empty((n + 1, 6))

        def feed() -> None:  # trajectory outputs → plant inputs
            if names["Real"]:
                b.fmu.setReal(src["Real"][1], a.fmu.getReal(src["Real"][0]))
            if names["Boolean"]:
                b.fmu.setBoolean(src["Boolean"][1], a.fmu.getBoolean(src["Boolean"][0]))

        for s in (a, b):
            s.call("setupExperiment", lambda s=s: s.fmu.setupExperiment(startTime=0.0, stopTime=stop))
        a.call("enterInitializationMode", a.fmu.enterInitializationMode)
        a.call("exitInitializationMode", a.fmu.exitInitializationMode)
        b.call("enterInitializationMode", b.fmu.enterInitializationMode)
        b.call("setting the inputs", feed)
        b.call("exitInitializationMode", b.fmu.exitInitializationMode)
        for k in range(n + 1):
            if k > 0:
                t0, h = float(times[k - 1]), float(times[k] - times[k - 1])
                b.call("setting the inputs", feed)
                a.call(f"doStep at t = {t0:g} s", lambda: a.fmu.doStep(t0, h))
                b.call(f"doStep at t = {t0:g} s", lambda: b.fmu.doStep(t0, h))
            cmd[k] = a.call("getReal", lambda: a.fmu.getReal(vr_cmd))
            scan[k] = a.call("getBoolean", lambda: a.fmu.getBoolean(vr_scan))[0]
            q_meas[k] = b.call("getReal", lambda: b.fmu.getReal(vr_meas))
    finally:
        for s in (b, a):
            if s is not None:
                s.close()
    tcp_meas = (robot.fk_fast(q_meas) @ meta["tool"])[:, :3, 3]
    return CosimResult(t=times, q_cmd=cmd[:, :6], q_meas=q_meas, scan=scan, tcp_cmd=cmd[:, 6:],
                       tcp_meas=tcp_meas, step=step, connections=connections, measured=meas_names,
                       robot_model=meta["robot_model"])


def _max_rms(x: np.ndarray) -> tuple[float | None, float | None]:
    if len(x) == 0:
        return None, None
    return float(np.abs(x).max()), float(np.sqrt(np.mean(np.square(x))))


def cosim_report(result: CosimResult) -> dict:
    """Tracking error per joint (max and RMS, rad and deg) and the TCP deviation (mm) while
    scanning and over the whole run."""
    joints = []
    err = result.joint_error
    for j in range(6):
        mx, rms = _max_rms(err[:, j])
        joints.append({"joint": j + 1, "command": COMMANDED[j], "measured": result.measured[j],
                       "max_error_rad": mx, "max_error_deg": math.degrees(mx),
                       "rms_error_rad": rms, "rms_error_deg": math.degrees(rms)})
    dev = result.tcp_deviation * 1e3
    scan_max, scan_rms = _max_rms(dev[result.scan])
    all_max, all_rms = _max_rms(dev)
    contour_max, contour_rms = _max_rms(result.contour_deviation * 1e3)
    return {
        "robot_model": result.robot_model, "step_s": result.step, "steps": len(result.t) - 1,
        "duration_s": float(result.t[-1]), "connections": result.connections,
        "measured": list(result.measured), "joints": joints,
        "scanning_samples": int(result.scan.sum()),
        "tcp_deviation_scanning_max_mm": scan_max, "tcp_deviation_scanning_rms_mm": scan_rms,
        "tcp_deviation_max_mm": all_max, "tcp_deviation_rms_mm": all_rms,
        "tcp_contour_deviation_scanning_max_mm": contour_max,
        "tcp_contour_deviation_scanning_rms_mm": contour_rms,
    }
