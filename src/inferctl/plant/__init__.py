"""inferctl.plant: the flexible beam (thesis Ch. 2).

- :mod:`~inferctl.plant.beam`: analytical Euler-Bernoulli free-free beam (eq. (2.15)-(2.20)).
- :mod:`~inferctl.plant.fem`: Hermite finite elements, attachments, modal state space,
  and the engineer's model (Fig. 2.5).
- :mod:`~inferctl.plant.twin`: the digital twin of the setup (SPEC stage 1).
- :mod:`~inferctl.plant.channels`: selections of inputs, measured outputs and performance
  variables (the thesis's loop and the MIMO configurations of issue 20).
- :mod:`~inferctl.plant.twin_channels`: the twin's exact FRF, linear model and closed loop for a
  selection (``DigitalTwin.with_channels``).
- :mod:`~inferctl.plant.twin_config`: every twin parameter from a nested table, checked and
  documented.
"""

from inferctl.plant.beam import Beam, BeamGeometry, Material
from inferctl.plant.channels import (
    CHANNEL_PRESETS,
    Channels,
    Combination,
    PointMotion,
    channels_from_mapping,
)
from inferctl.plant.fem import EngineerModelOptions, engineer_model
from inferctl.plant.twin import REFERENCE_EXCITATION, ClosedLoopRecord, DigitalTwin, TwinParams
from inferctl.plant.twin_channels import ChannelRecord, ChannelTwin
from inferctl.plant.twin_config import TWIN_PARAM_SPECS, twin_param_docs, twin_params_from_mapping

__all__ = [
    "CHANNEL_PRESETS",
    "REFERENCE_EXCITATION",
    "TWIN_PARAM_SPECS",
    "Beam",
    "BeamGeometry",
    "ChannelRecord",
    "ChannelTwin",
    "Channels",
    "ClosedLoopRecord",
    "Combination",
    "DigitalTwin",
    "EngineerModelOptions",
    "Material",
    "PointMotion",
    "TwinParams",
    "channels_from_mapping",
    "engineer_model",
    "twin_param_docs",
    "twin_params_from_mapping",
]
