"""Build the UDrobot plant FMU from ``fmus/`` and ``bench/udrobot.toml``.

Only Python and a C compiler are needed.  The packaged FMU holds the sources, a
generated ``sources/parameters.h`` with the TOML values as C defaults, the TOML
values as parameter start values in its modelDescription.xml, and a binary for
this platform.  fmpy reads the build configuration (FMI 2: the <SourceFiles> of the
modelDescription.xml; FMI 3: sources/buildDescription.xml) and zips the result; the
compiler is called directly so that CMake is not needed.

Cache: ``<repo>/build/fmu/`` in a source checkout, else ``$XDG_CACHE_HOME/udrobot-bench/fmu``
(``~/.cache/...``).  A build is reused while the SHA-256 of the sources, the
parameter file and this module (the recipe) is unchanged.
"""
from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import fmpy
from fmpy.util import create_zip_archive

from .. import params, shipped
from .errors import FmuBuildError
from .variables import EXTRA_PARAMETERS, fmu_parameter_name

MODEL = "UDrobot"


@dataclass(frozen=True)
class Flavour:
    """How one FMI version of the FMU is packaged from the same C sources."""

    fmi_version: str
    file_name: str
    glue: str                                         # the framework file with the FMI API
    binary_dir: str                                   # binaries/<binary_dir>/
    with_build_description: bool
    model_description: Callable[[ET.Element], bytes]  # from the (patched) FMI 2 modelDescription


def _fmi2_model_description(md2: ET.Element) -> bytes:
    return ET.tostring(md2, encoding="UTF-8", xml_declaration=True)


def _fmi3_model_description(md2: ET.Element) -> bytes:
    """The FMI 3.0 modelDescription.xml of the same variables (Float64, same value references)."""
    keep = ("modelName", "description", "author", "version", "generationTool", "variableNamingConvention")
    root = ET.Element("fmiModelDescription", {"fmiVersion": "3.0", "instantiationToken": md2.get("guid"),
                                              **{k: md2.get(k) for k in keep if md2.get(k) is not None}})
    cs2 = md2.find("CoSimulation")
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": cs2.get("modelIdentifier"),
        "canHandleVariableCommunicationStepSize": cs2.get("canHandleVariableCommunicationStepSize", "false"),
        "canGetAndSetFMUState": cs2.get("canGetAndSetFMUstate", "false"),
        "canSerializeFMUState": cs2.get("canSerializeFMUstate", "false")})
    for name in ("UnitDefinitions", "DefaultExperiment"):
        if md2.find(name) is not None:
            root.append(md2.find(name))
    variables = list(md2.find("ModelVariables"))
    mv = ET.SubElement(root, "ModelVariables")
    for sv in variables:
        attrs = {k: sv.get(k) for k in ("name", "valueReference", "description", "causality", "variability", "initial")
                 if sv.get(k) is not None}
        ET.SubElement(mv, "Float64", {**attrs, **sv.find("Real").attrib})
    ms = ET.SubElement(root, "ModelStructure")
    for kind, tag in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        for unknown in md2.find(f"ModelStructure/{kind}"):
            ET.SubElement(ms, tag, {"valueReference": variables[int(unknown.get("index")) - 1].get("valueReference")})
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


FLAVOURS: dict[str, Flavour] = {
    "2.0": Flavour("2.0", f"{MODEL}.fmu", "fmi2Functions.c", fmpy.platform, False, _fmi2_model_description),
    "3.0": Flavour("3.0", f"{MODEL}-fmi3.fmu", "fmi3Functions.c", fmpy.platform_tuple, True, _fmi3_model_description),
}


# ---------------------------------------------------------------- where things are

def _repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


def sources_dir() -> Path:
    """The ``fmus/`` folder (UDrobot model and framework) of the source checkout or the installed package."""
    fmus = shipped.folder(shipped.FMU_SOURCES)
    if not (fmus / MODEL / "modelDescription.xml").is_file():
        raise FmuBuildError(f"the FMU sources are not at {fmus} (fmus/{MODEL}, fmus/framework): "
                            "build from a source checkout of udrobot-bench")
    return fmus


def default_cache_dir() -> Path:
    """``<repo>/build/fmu`` in a source checkout, else the user cache directory."""
    repo = _repo_root()
    if (repo / "pyproject.toml").is_file() and (repo / "fmus").is_dir():
        return repo / "build" / "fmu"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "udrobot-bench" / "fmu"


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else the first of cc, gcc, clang on the PATH."""
    cc = os.environ.get("CC")
    for command in ([shlex.split(cc)] if cc else [["cc"], ["gcc"], ["clang"]]):
        if command and shutil.which(command[0]):
            return command
    tried = f"$CC={cc!r}" if cc else "cc, gcc, clang"
    raise FmuBuildError(f"no C compiler found (tried {tried}); the UDrobot FMU is compiled from C sources: "
                        "install gcc (Debian/Ubuntu: apt-get install gcc; Fedora: dnf install gcc; "
                        "macOS: xcode-select --install) or set CC")


def _fingerprint(fmus: Path, parameter_file: Path, flavour: Flavour, compiler: list[str]) -> str:
    h = hashlib.sha256(Path(__file__).read_bytes())   # the recipe: this module
    h.update(f"\0{flavour.fmi_version}\0{' '.join(compiler)}\0".encode())
    for path in sorted(p for p in fmus.rglob("*") if p.is_file()):
        h.update(path.relative_to(fmus).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(parameter_file.read_bytes())
    return h.hexdigest()


# ---------------------------------------------------------------- what goes into the FMU

def parameters_header(robot: params.RobotParameters) -> str:
    """C defaults of the physical parameters (sources/parameters.h), from the TOML."""
    lines = [f"    [vr_{fmu_parameter_name(p.name)}] = {p.value!r},   /* {p.unit} */ \\" for p in robot.plant.values()]
    return "\n".join([f"/* Generated by bench/fmu/build.py from {robot.path.name}: do not edit. */",
                      "#ifndef UDROBOT_PARAMETERS_H", "#define UDROBOT_PARAMETERS_H", "",
                      "#define PARAMETER_DEFAULTS \\", *lines, "", "#endif", ""])


def model_description_with_start_values(xml: Path, robot: params.RobotParameters) -> ET.Element:
    """The FMI 2 modelDescription.xml with the TOML values as parameter start values."""
    root = ET.parse(xml).getroot()
    wanted = {fmu_parameter_name(key): p for key, p in robot.plant.items()}
    seen = set()
    for sv in root.iter("ScalarVariable"):
        name = sv.get("name")
        if sv.get("causality") != "parameter" or name in EXTRA_PARAMETERS:
            continue
        if name not in wanted:
            raise FmuBuildError(f"{xml}: parameter {name!r} has no value in {robot.path} [plant]")
        sv.find("Real").set("start", repr(wanted[name].value))
        seen.add(name)
    missing = [f"[plant].{p.name} (FMU parameter {n!r})" for n, p in wanted.items() if n not in seen]
    if missing:
        raise FmuBuildError(f"{robot.path}: {', '.join(missing)} not in {xml}: add the parameter to "
                            f"modelDescription.xml and config.h of fmus/{MODEL}")
    return root


def _stage(stage: Path, fmus: Path, robot: params.RobotParameters, flavour: Flavour) -> None:
    model, framework = fmus / MODEL, fmus / "framework"
    sources = stage / "sources"
    sources.mkdir(parents=True)
    for f in [*framework.glob("*.h"), framework / "instance.c", framework / flavour.glue, *model.glob("*.[ch]")]:
        shutil.copy2(f, sources / f.name)
    if flavour.with_build_description:
        shutil.copy2(model / "buildDescription.xml", sources / "buildDescription.xml")
    (sources / "parameters.h").write_text(parameters_header(robot))
    md2 = model_description_with_start_values(model / "modelDescription.xml", robot)
    (stage / "modelDescription.xml").write_bytes(flavour.model_description(md2))
    (stage / "documentation").mkdir()
    shutil.copy2(model / "readme.md", stage / "documentation" / "readme.md")


def _compile(stage: Path, flavour: Flavour, compiler: list[str]) -> None:
    md = fmpy.read_model_description(str(stage))
    config = md.buildConfigurations[0]
    files = config.sourceFileSets[0]
    defines = [f"-D{d.name}" + (f"={d.value}" if d.value else "") for d in files.preprocessorDefinitions]
    binary = stage / "binaries" / flavour.binary_dir / f"{config.modelIdentifier}{fmpy.sharedLibraryExtension}"
    binary.parent.mkdir(parents=True)
    command = [*compiler, "-shared", "-fPIC", "-O2", "-std=c99", "-I", str(stage / "sources"), *defines,
               *(str(stage / "sources" / f) for f in files.sourceFiles), "-o", str(binary), "-lm"]
    try:
        result = subprocess.run(command, capture_output=True, text=True)
    except OSError as exc:
        raise FmuBuildError(f"cannot run the C compiler {compiler[0]!r}: {exc}") from None
    if result.returncode != 0:
        raise FmuBuildError(f"compiling the {MODEL} FMU failed:\n$ {shlex.join(command)}\n{result.stderr.strip()}")


# ---------------------------------------------------------------- the public entry points

def build(out_dir: str | Path | None = None, *, force: bool = False, fmi_version: str = "2.0",
          parameters_path: str | Path | None = None) -> Path:
    """Path of a ready UDrobot FMU in out_dir (default: the cache); built unless up to date (or force)."""
    if fmi_version not in FLAVOURS:
        raise ValueError(f"fmi_version {fmi_version!r}: expected one of {', '.join(FLAVOURS)}")
    flavour = FLAVOURS[fmi_version]
    fmus = sources_dir()
    robot = params.load(parameters_path)
    compiler = find_compiler()
    out = Path(out_dir) if out_dir is not None else default_cache_dir()
    target, stamp = out / flavour.file_name, out / f"{flavour.file_name}.sha256"
    digest = _fingerprint(fmus, robot.path, flavour, compiler)
    if not force and target.is_file() and stamp.is_file() and stamp.read_text().strip() == digest:
        return target
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=".build-") as tmp:
        stage = Path(tmp) / "fmu"
        _stage(stage, fmus, robot, flavour)
        _compile(stage, flavour, compiler)
        archive = Path(tmp) / flavour.file_name
        create_zip_archive(archive, stage)
        os.replace(archive, target)
    stamp.write_text(digest + "\n")
    return target


def ensure_built(out_dir: str | Path | None = None, *, fmi_version: str = "2.0") -> Path:
    """The cached FMU, built first if it is missing or stale."""
    return build(out_dir, fmi_version=fmi_version)
