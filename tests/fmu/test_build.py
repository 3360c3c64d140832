"""The FMU's description, its build and its packaging: one source of truth, valid FMU, clear errors."""
from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu

from bench import params
from bench.fmu import INPUTS, OUTPUTS, FmuBuildError, FmuError, Plant, build, fmu_parameter_name
from bench.fmu.variables import EXTRA_PARAMETERS, REQUIRED
from support.fmu import PLANT
from support.paths import ROOT

MODEL = ROOT / "fmus" / "UDrobot"
TOML = params.load()


def c_value_references() -> dict[str, int]:
    text = (MODEL / "config.h").read_text()
    pairs = re.findall(r"^\s*X\(\s*(\d+),\s*(\w+)\)", text, flags=re.MULTILINE)
    assert pairs, "no X(vr, name) entries found in config.h"
    return {name: int(vr) for vr, name in pairs}


def committed_xml() -> ET.Element:
    return ET.parse(MODEL / "modelDescription.xml").getroot()


def test_value_references_of_the_c_code_and_the_xml_agree():
    variables = list(committed_xml().find("ModelVariables"))
    xml = {sv.get("name"): int(sv.get("valueReference")) for sv in variables}
    assert xml == c_value_references()
    # ModelStructure indices are positions: the XML lists the variables in value-reference order
    assert [int(sv.get("valueReference")) for sv in variables] == list(range(len(variables)))


def test_model_structure_lists_exactly_the_outputs():
    root = committed_xml()
    variables = list(root.find("ModelVariables"))
    listed = [variables[int(u.get("index")) - 1].get("name") for u in root.find("ModelStructure/Outputs")]
    assert listed == [sv.get("name") for sv in variables if sv.get("causality") == "output"] == list(OUTPUTS)


def test_every_toml_key_is_a_parameter_with_the_toml_start_value_and_unit():
    by_name = {sv.get("name"): sv for sv in committed_xml().find("ModelVariables")}
    for key, p in TOML.plant.items():
        sv = by_name.get(fmu_parameter_name(key))
        assert sv is not None, f"[plant].{key} has no FMU parameter"
        assert sv.get("causality") == "parameter"
        real = sv.find("Real")
        assert float(real.get("start")) == p.value, f"{key}: start {real.get('start')} != TOML {p.value}"
        assert real.get("unit") == p.unit, f"{key}: unit {real.get('unit')} != TOML {p.unit}"


def test_the_only_other_parameters_are_h_int_and_the_initial_state():
    fmu_names = {fmu_parameter_name(k) for k in TOML.plant}
    others = {sv.get("name") for sv in committed_xml().find("ModelVariables")
              if sv.get("causality") == "parameter" and sv.get("name") not in fmu_names}
    assert others == set(EXTRA_PARAMETERS)


def test_the_bench_variables_exist_with_their_causality():
    causality = {sv.get("name"): sv.get("causality") for sv in committed_xml().find("ModelVariables")}
    assert all(n in causality for n in REQUIRED)
    assert all(causality[n] == "output" for n in OUTPUTS)
    assert all(causality[n] == "input" for n in INPUTS)


def test_the_built_fmu_and_the_source_folder_validate_with_zero_problems(fmu_path):
    assert validate_fmu(str(fmu_path)) == []
    assert validate_fmu(str(MODEL)) == []
    names = zipfile.ZipFile(fmu_path).namelist()
    assert f"binaries/{fmpy.platform}/UDrobot{fmpy.sharedLibraryExtension}" in names
    assert {"sources/model.c", "sources/parameters.h", "sources/fmi2Functions.c"} <= set(names)


def test_packaged_start_values_and_c_defaults_equal_the_toml(fmu_path):
    md = fmpy.read_model_description(str(fmu_path))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    for key, value in PLANT.items():
        assert start[fmu_parameter_name(key)] == value
    with Plant(fmu_path) as plant:
        names = sorted(start)
        assert dict(zip(names, plant.get(names))) == {n: start[n] for n in names}   # parameters.h == XML


def _toml_with(tmp_path: Path, old: str, new: str) -> Path:
    text = TOML.path.read_text()
    assert old in text
    path = tmp_path / "robot.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_the_cache_rebuilds_only_when_sources_or_parameters_change(tmp_path):
    first = build(tmp_path)
    stamp = first.stat().st_mtime_ns
    assert build(tmp_path) == first and first.stat().st_mtime_ns == stamp       # reused
    heavier = _toml_with(tmp_path, "m        = { value = 6.0,", "m        = { value = 7.25,")
    assert build(tmp_path, parameters_path=heavier) == first
    assert first.stat().st_mtime_ns != stamp                                    # rebuilt
    with Plant(first) as plant:
        assert plant.get(["m"]) == [7.25]


def test_a_toml_key_without_an_fmu_parameter_is_a_build_error(tmp_path):
    extra = _toml_with(tmp_path, "\n[plant]\n",
                       '\n[plant]\nfin_area = { value = 0.1, unit = "m2", doc = "d", source = "s" }\n')
    with pytest.raises(FmuBuildError, match=r"fin_area.*modelDescription.xml"):
        build(tmp_path, parameters_path=extra)


def test_a_missing_compiler_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-c-compiler")
    with pytest.raises(FmuBuildError, match="install gcc"):
        build(tmp_path, force=True)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's own build path needs CMake")
def test_fmpy_compiles_the_source_fmu_from_its_own_description(fmu_path, tmp_path):
    from fmpy.build import build_platform_binary
    unzipdir = Path(fmpy.extract(str(fmu_path), tmp_path / "fmu"))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "cmake")
    result = fmpy.simulate_fmu(str(unzipdir), stop_time=0.5, output_interval=0.01, output=["z", "f_z"])
    with Plant(fmu_path) as plant:
        for _ in range(50):
            plant.do_step(0.01)
        assert result["z"][-1] == pytest.approx(plant.outputs.z, rel=1e-12)


def test_plant_rejects_a_missing_file(tmp_path):
    with pytest.raises(FmuError, match="no such FMU file"):
        Plant(tmp_path / "nothing.fmu")


def test_plant_rejects_a_file_that_is_not_an_fmu(tmp_path):
    bogus = tmp_path / "bogus.fmu"
    bogus.write_text("not a zip archive")
    with pytest.raises(FmuError, match="not an FMU"):
        Plant(bogus)


def test_plant_names_the_variables_an_fmu_lacks(fmu_path, tmp_path):
    other = tmp_path / "other.fmu"
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(other, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'name="contact"', b'name="touch"').replace(b'name="n3"', b'name="n3_rpm"')
            dst.writestr(item, data)
    with pytest.raises(FmuError, match="missing variables: contact, n3$"):
        Plant(other)
