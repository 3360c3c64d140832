"""The UDrobot controller: the paper's Section 4 on a DroneCAN bus.

A pure core (:class:`Controller`: sensor samples in, commands out, simulated time
from the messages) and a thin process shell (:mod:`bench.controller.app`, started
as ``python -m bench.controller`` or ``udrobot-controller``).  Nothing here imports
the plant, the FMU or the bench's device models: the controller knows the world
only through the bus.
"""
from bench.controller.config import ConfigError, ControllerConfig, default_config, load_config
from bench.controller.core import Command, Controller, Health, Mode, Setpoint

__all__ = ["Command", "ConfigError", "Controller", "ControllerConfig", "Health", "Mode", "Setpoint",
           "default_config", "load_config"]
