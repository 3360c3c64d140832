"""udrobot-bench: FMI co-simulation and HIL test bench for the UDrobot underwater drone."""

__version__ = "0.1.0"
