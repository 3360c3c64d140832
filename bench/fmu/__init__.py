"""The UDrobot plant as an FMU: build it from its C sources, run it fast through fmpy.

- ``build()`` / ``ensure_built()`` (``bench.fmu.build``): package ``fmus/UDrobot`` with
  the values of ``bench/udrobot.toml`` into a ready FMU, cached by content hash.
- ``Plant`` (``bench.fmu.plant``): the FMI 2.0 Co-Simulation FMU stepped in simulated
  time, rotor speeds and payload in, ``OUTPUTS`` out.

Errors: ``FmuError`` (the file is not a usable UDrobot FMU: missing, not an FMU, missing
variables), its subclass ``FmuBuildError`` (cannot build, e.g. no C compiler), and
``PlantError`` (the FMU returned an error status while running, with its log message).
"""
from .build import build, default_cache_dir, ensure_built, find_compiler
from .errors import FmuBuildError, FmuError, PlantError
from .plant import Plant, PlantOutputs, model_description
from .variables import INDEX, INPUTS, NO_PAYLOAD, OUTPUTS, PAYLOAD, ROTORS, START, Payload, fmu_parameter_name

__all__ = ["FmuBuildError", "build", "default_cache_dir", "ensure_built", "find_compiler", "FmuError", "Plant",
           "PlantError", "PlantOutputs", "INDEX", "INPUTS", "NO_PAYLOAD", "OUTPUTS", "PAYLOAD", "ROTORS", "START",
           "Payload", "fmu_parameter_name", "model_description"]
