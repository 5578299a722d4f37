"""inferctl.plant: the flexible beam (thesis Ch. 2).

- :mod:`~inferctl.plant.beam`: analytical Euler-Bernoulli free-free beam (eq. (2.15)-(2.20)).
- :mod:`~inferctl.plant.fem`: Hermite finite elements, attachments, modal state space,
  and the engineer's model (Fig. 2.5).
- :mod:`~inferctl.plant.twin`: the digital twin of the setup (SPEC stage 1).
"""

from inferctl.plant.beam import Beam, BeamGeometry, Material
from inferctl.plant.fem import EngineerModelOptions, engineer_model
from inferctl.plant.twin import REFERENCE_EXCITATION, ClosedLoopRecord, DigitalTwin, TwinParams

__all__ = [
    "REFERENCE_EXCITATION",
    "Beam",
    "BeamGeometry",
    "ClosedLoopRecord",
    "DigitalTwin",
    "EngineerModelOptions",
    "Material",
    "TwinParams",
    "engineer_model",
]
