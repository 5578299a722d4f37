"""inferctl.plant: the flexible beam (thesis Ch. 2).

- :mod:`~inferctl.plant.beam`: analytical Euler-Bernoulli free-free beam (eq. (2.15)-(2.20)).
- :mod:`~inferctl.plant.fem`: Hermite finite elements, attachments, modal state space,
  and the engineer's model (Fig. 2.5).
- :mod:`~inferctl.plant.twin`: the digital twin of the setup (SPEC stage 1).
- :mod:`~inferctl.plant.twin_config`: every twin parameter from a nested table, checked and
  documented.
"""

from inferctl.plant.beam import Beam, BeamGeometry, Material
from inferctl.plant.fem import EngineerModelOptions, engineer_model
from inferctl.plant.twin import REFERENCE_EXCITATION, ClosedLoopRecord, DigitalTwin, TwinParams
from inferctl.plant.twin_config import TWIN_PARAM_SPECS, twin_param_docs, twin_params_from_mapping

__all__ = [
    "REFERENCE_EXCITATION",
    "TWIN_PARAM_SPECS",
    "Beam",
    "BeamGeometry",
    "ClosedLoopRecord",
    "DigitalTwin",
    "EngineerModelOptions",
    "Material",
    "TwinParams",
    "engineer_model",
    "twin_param_docs",
    "twin_params_from_mapping",
]
