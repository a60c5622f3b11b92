"""FMU emitter: the timed joint trajectory as an FMI 2.0 Co-Simulation source FMU.

The FMU plays the sampled trajectory: outputs ``q1``..``q6`` (Real, rad), ``scan`` (Boolean,
laser on) and ``tcp_x``, ``tcp_y``, ``tcp_z`` (Real, m, robot base frame, FK(q)·tool).
Between samples q and the TCP are interpolated linearly and scan keeps the value of the
latest sample at or before t; at a sample time (within 1e-9·max(1, t)) the stored sample is
returned exactly; after the end the last sample holds.

It is a source FMU: the C source is in ``sources/`` (and listed in the modelDescription), the
samples in ``resources/trajectory.txt`` (shortest round-trip decimals, read back with strtod
exactly), the robot model, tool, sample rate and cycle time in ``resources/scanpost.json``,
and a binary for the current platform, compiled at export time with the system C compiler
(``CC``, else ``cc``, ``gcc`` or ``clang``) against the FMI 2 headers shipped with fmpy.

The renderers return text and do no I/O; :func:`build_fmu` compiles and zips. The same
inputs give the same bytes: the GUID is a hash of the data, the zip entries have fixed
times and order, and the compiler runs in a temporary folder on relative paths without -g.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shlex
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from string import Template
from xml.sax.saxutils import quoteattr

import numpy as np

from .. import __version__
from ..emit.dialects import template
from ..errors import InputError
from ..robot.arm import robots_dir

# fmpy is imported where used: heavy to load, and `import postproc` stays fast

MODEL_IDENTIFIER = "scanpost_trajectory"
TABLE_FILE = "trajectory.txt"   # the name the C source reads (TABLE_FILE there too)
META_FILE = "scanpost.json"
#: (name, value reference, unit, description) of the Real outputs, in the table's column order
REAL_OUTPUTS = tuple((f"q{j}", j, "rad", f"joint {j} (the controller's joint value)") for j in range(1, 7)) + (
    ("tcp_x", 7, "m", "TCP x in the robot base frame (FK(q)·tool)"),
    ("tcp_y", 8, "m", "TCP y in the robot base frame (FK(q)·tool)"),
    ("tcp_z", 9, "m", "TCP z in the robot base frame (FK(q)·tool)"))
SCAN_OUTPUT = ("scan", 10, "laser on (the scanner trigger)")
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class TrajectorySamples:
    """What the trajectory FMU plays.

    t: (K,) s, strictly increasing. q: (K, 6) rad. scan: (K,) bool, laser on.
    tcp: (K, 3) m, TCP position in the robot base frame. robot_model: name of a shipped model
    (or a model folder). tool: (4, 4) flange → TCP, m. rate: sample rate, Hz.
    cycle_time: s.
    """

    t: np.ndarray
    q: np.ndarray
    scan: np.ndarray
    tcp: np.ndarray
    robot_model: str
    tool: np.ndarray
    rate: float
    cycle_time: float

    def __post_init__(self) -> None:
        k = len(self.t)
        shapes = {"t": (self.t, (k,)), "q": (self.q, (k, 6)), "scan": (self.scan, (k,)),
                  "tcp": (self.tcp, (k, 3)), "tool": (self.tool, (4, 4))}
        for name, (a, shape) in shapes.items():
            if np.shape(a) != shape:
                raise InputError(f"{name} has shape {np.shape(a)}, expected {shape}", stage="fmu")
        if k == 0 or not all(np.isfinite(np.asarray(a, float)).all() for a, _ in shapes.values()):
            raise InputError("the trajectory is empty or not finite", stage="fmu")
        if (np.diff(self.t) <= 0).any():
            raise InputError("the sample times are not strictly increasing", stage="fmu")
        if not (self.rate > 0 and self.cycle_time >= 0):
            raise InputError("the sample rate must be positive and the cycle time ≥ 0", stage="fmu")

    @classmethod
    def from_trajectory(cls, traj, robot, tool: np.ndarray, rate: float) -> TrajectorySamples:
        """The samples of a :class:`postproc.motion.timing.Trajectory` on ``robot``
        (:class:`postproc.robot.arm.Robot`) with the flange → TCP ``tool`` (4, 4), sampled at
        ``rate`` Hz. The TCP is FK(q)·tool."""
        tool = np.asarray(tool, float)
        tcp = (robot.fk_fast(traj.q) @ tool)[:, :3, 3]
        shipped = robot.folder.resolve() == (robots_dir() / robot.name).resolve()
        return cls(t=np.asarray(traj.t, float), q=np.asarray(traj.q, float),
                   scan=np.asarray(traj.scan, bool), tcp=tcp,
                   robot_model=robot.name if shipped else str(robot.folder), tool=tool,
                   rate=float(rate), cycle_time=float(traj.cycle_time))


def trajectory_table(samples: TrajectorySamples) -> str:
    """The table the FMU reads: a line ``scanpost-trajectory 1 K``, then K lines
    ``t q1..q6 scan tcp_x tcp_y tcp_z`` (s, rad, 0/1, m) in shortest round-trip decimals."""
    rows = np.column_stack([samples.t, samples.q, samples.scan.astype(float), samples.tcp])
    lines = [f"scanpost-trajectory 1 {len(rows)}"]
    lines += [" ".join(map(repr, row)) for row in rows.tolist()]
    return "\n".join(lines) + "\n"


def trajectory_meta(samples: TrajectorySamples) -> str:
    """``resources/scanpost.json``: robot model, tool (4×4, m), sample rate, cycle time and
    the scanpost version, for the co-simulation."""
    return json.dumps({
        "format": "scanpost trajectory FMU", "scanpost_version": __version__,
        "robot_model": samples.robot_model, "tool": samples.tool.tolist(), "tool_units": "m",
        "frame": "robot base", "rate_hz": samples.rate, "cycle_time_s": samples.cycle_time,
        "samples": len(samples.t),
        "outputs": {"q1..q6": "rad", "tcp_x, tcp_y, tcp_z": "m", "scan": "laser on"},
    }, indent=2) + "\n"


def trajectory_guid(table: str, meta: str) -> str:
    """A GUID derived from the data (the same data give the same GUID)."""
    h = hashlib.sha256()
    for text in (table, meta, trajectory_c_source("")):
        h.update(text.encode("utf-8"))
        h.update(b"\0")
    d = h.hexdigest()
    return f"{{{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}}}"


def trajectory_c_source(guid: str) -> str:
    """The C source of the player (the shipped template ``fmu_trajectory.c``)."""
    return Template(template("fmu_trajectory.c")).substitute(guid=guid)


def trajectory_model_description(guid: str, samples: TrajectorySamples) -> str:
    """The modelDescription.xml of the trajectory FMU."""
    variables, unknowns = [], []
    for index, (name, vr, unit, text) in enumerate(REAL_OUTPUTS, 1):
        variables.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" causality="output" '
                         f'variability="continuous" initial="calculated" description={quoteattr(text)}>\n'
                         f'      <Real unit="{unit}"/>\n    </ScalarVariable>')
        unknowns.append(f'      <Unknown index="{index}" dependencies=""/>')
    name, vr, text = SCAN_OUTPUT
    variables.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" causality="output" '
                     f'variability="discrete" initial="calculated" description={quoteattr(text)}>\n'
                     f'      <Boolean/>\n    </ScalarVariable>')
    unknowns.append(f'      <Unknown index="{len(REAL_OUTPUTS) + 1}" dependencies=""/>')
    unknown_text = "\n".join(unknowns)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="scanpost trajectory" guid="{guid}"
  description="Timed joint trajectory of a scanpost scan program ({len(samples.t)} samples at {samples.rate:g} Hz)"
  generationTool="scanpost {__version__}" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false"
    canSerializeFMUstate="false" providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="{MODEL_IDENTIFIER}.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="{180 / np.pi!r}"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="{samples.cycle_time!r}" stepSize="{1 / samples.rate!r}"/>
  <ModelVariables>
{chr(10).join(variables)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{unknown_text}
    </Outputs>
    <InitialUnknowns>
{unknown_text}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def build_trajectory_fmu(samples: TrajectorySamples) -> bytes:
    """The trajectory FMU (the .fmu file's bytes); raises InputError without a C compiler."""
    table = trajectory_table(samples)
    meta = trajectory_meta(samples)
    guid = trajectory_guid(table, meta)
    return build_fmu(MODEL_IDENTIFIER, trajectory_model_description(guid, samples),
                     {f"{MODEL_IDENTIFIER}.c": trajectory_c_source(guid)},
                     {TABLE_FILE: table, META_FILE: meta})


def find_compiler() -> list[str]:
    """The C compiler command: ``CC`` (split like a shell), else cc, gcc or clang on PATH."""
    cc = os.environ.get("CC", "").strip()
    if cc:
        args = shlex.split(cc)
        exe = shutil.which(args[0])
        if exe is None:
            raise InputError(f"the C compiler CC={cc!r} is not found; the FMU's binary is "
                             "compiled at export time (set CC to a C compiler)", stage="fmu")
        return [exe, *args[1:]]
    for name in ("cc", "gcc", "clang"):
        exe = shutil.which(name)
        if exe is not None:
            return [exe]
    raise InputError("no C compiler found (cc, gcc or clang on PATH, or CC): the FMU's binary "
                     "is compiled at export time", stage="fmu")


def build_fmu(model_identifier: str, model_description_xml: str, sources: dict[str, str],
              resources: dict[str, bytes | str]) -> bytes:
    """Compile ``sources`` (file name → C text; the .c files are compiled) for the current
    platform and zip an FMI 2.0 source FMU with ``resources`` (file name → content); return
    the .fmu bytes. Raises InputError (stage "fmu") if no compiler is found or it fails."""
    import fmpy

    for name in [*sources, *resources]:
        if not name or name.startswith("/") or "\\" in name or ".." in name.split("/"):
            raise InputError(f"the FMU file name {name!r} is not a plain relative path", stage="fmu")
    c_files = sorted(f"sources/{n}" for n in sources if n.endswith(".c"))
    if not c_files:
        raise InputError("the FMU has no C source to compile", stage="fmu")
    library = f"{model_identifier}{fmpy.sharedLibraryExtension}"
    headers = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    command = [*find_compiler(), "-shared", "-fPIC", "-O2", "-std=c99", "-I", headers,
               "-o", library, *c_files, "-lm"]
    with tempfile.TemporaryDirectory(prefix="scanpost-fmu-") as tmp:
        os.mkdir(os.path.join(tmp, "sources"))
        for name, text in sources.items():
            with open(os.path.join(tmp, "sources", name), "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
        try:
            done = subprocess.run(command, cwd=tmp, capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise InputError(f"the C compiler {command[0]} could not run ({exc})", stage="fmu") from exc
        if done.returncode != 0 or not os.path.isfile(os.path.join(tmp, library)):
            output = (done.stderr or done.stdout).strip().splitlines()
            raise InputError(f"compiling the FMU's binary failed ({shlex.join(command[:1])} exit "
                             f"{done.returncode})" + (": " + " / ".join(output[:5]) if output else ""),
                             stage="fmu")
        with open(os.path.join(tmp, library), "rb") as fh:
            binary = fh.read()
    entries: dict[str, bytes] = {f"binaries/{fmpy.platform}/{library}": binary}
    entries.update({f"sources/{n}": t.encode("utf-8") for n, t in sources.items()})
    entries.update({f"resources/{n}": c.encode("utf-8") if isinstance(c, str) else c
                    for n, c in resources.items()})
    return _zip(model_description_xml.encode("utf-8"), entries)


def _zip(model_description: bytes, entries: dict[str, bytes]) -> bytes:
    """The FMU archive: modelDescription.xml first, then the entries by name, fixed times."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in [("modelDescription.xml", model_description), *sorted(entries.items())]:
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            zf.writestr(info, data, compresslevel=6)
    return buf.getvalue()
