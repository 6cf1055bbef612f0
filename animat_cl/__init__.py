"""animat-cl: GRN-grown spring-mass swimmers with CPG control, swum in OpenCL.

An open implementation of "An animat's cell doctrine" (ECAL 2011).
"""

from .body import Body
from .config import Config
from .evaluator import DeviceError, Evaluator, SwimResult, Trajectory

__version__ = "0.1.0"

__all__ = ["Body", "Config", "DeviceError", "Evaluator", "SwimResult", "Trajectory", "__version__"]
