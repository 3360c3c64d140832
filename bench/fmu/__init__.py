"""The UDrobot plant as an FMU: build it from its C sources, run it fast through fmpy.

- ``build()`` / ``ensure_built()`` (``bench.fmu.build``): package ``fmus/UDrobot`` with
  the values of ``bench/udrobot.toml`` into a ready FMU, cached by content hash.
- ``Plant`` (``bench.fmu.plant``): the FMI 2.0 Co-Simulation FMU stepped in simulated
  time, rotor speeds and payload in, ``OUTPUTS`` out.

Errors: ``FmuBuildError`` (cannot build, e.g. no C compiler), ``FmuError`` (the file is
not a usable UDrobot FMU: missing, not an FMU, missing variables), ``PlantError`` (the
FMU returned an error status, with its log message).
"""
from .build import FmuBuildError, build, default_cache_dir, ensure_built, find_compiler
from .plant import FmuError, Plant, PlantError, PlantOutputs
from .variables import INDEX, INPUTS, NO_PAYLOAD, OUTPUTS, PAYLOAD, ROTORS, START, Payload, fmu_parameter_name

__all__ = ["FmuBuildError", "build", "default_cache_dir", "ensure_built", "find_compiler", "FmuError", "Plant",
           "PlantError", "PlantOutputs", "INDEX", "INPUTS", "NO_PAYLOAD", "OUTPUTS", "PAYLOAD", "ROTORS", "START",
           "Payload", "fmu_parameter_name"]
