"""animat-cl: GRN-grown spring-mass swimmers with CPG control, swum in OpenCL.

An open implementation of "An animat's cell doctrine" (ECAL 2011).
Importing it loads numpy and scipy only: OpenCL when an ``Evaluator`` is
made, matplotlib in ``animat_cl.plots`` alone.
"""

from .body import Body
from .config import Config
from .development import Embryo, develop
from .development_batch import develop_many
from .errors import UserError
from .evaluator import DeviceError, Evaluator, SwimResult, Trajectory
from .fitness import Assessment, assess, build_body
from .genome import DIE, DIV, NEURON, OTHER, RU, TF, Genome

__version__ = "0.1.0"

__all__ = ["Assessment", "Body", "Config", "DeviceError", "Embryo", "Evaluator", "Genome", "SwimResult",
           "Trajectory", "UserError", "assess", "build_body", "develop", "develop_many", "RU", "TF", "DIV", "DIE", "NEURON",
           "OTHER", "__version__"]
