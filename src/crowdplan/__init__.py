"""crowdplan: fast crowd navigation simulation and the A2CMP planner.

The simulator core (:mod:`crowdplan.sim`, :mod:`crowdplan.scenarios`) is numpy
only; learning code lives in :mod:`crowdplan.policies` and
:mod:`crowdplan.training` and imports torch lazily from there.
"""

__version__ = "0.1.0"
