"""Nominal physical parameters of the flexible-beam setup (thesis Sec. 2.1, tuned to Fig. 2.3).

The thesis gives the beam (steel, 500 x 20 x 2 mm), the actuator/sensor layout
(50, 250, 450 mm), the sampling rate (1 kHz), the sensor resolution (0.25 um) and
the measured mode frequencies (Fig. 2.3 and Sec. 2.3: suspension 4-5 Hz and 10 Hz,
flexible modes 35, 100 (rotational), 185, 330 (rotational) and 430 Hz).  It does
not give masses, spring stiffnesses or damping.  The values below were fitted once
(least squares on the logarithm of the seven frequencies, 30-element FEM with the
bracket attached, plus a soft target on the ratio of the collocated residues of
modes 5 and 3, about 0.2, so that the 185 Hz resonance is clearly visible in
``Gy`` as in Fig. 2.3) so that the FEM reproduces the measured modes; they are plain
numbers here so that every model (engineer's model, twin) starts from the same
nominal plant.  The fit needs an effective Young's modulus at the low end of the
handbook range and leaf-spring clamps of some mass near the beam ends: on a
uniform beam, 50 mm lies almost on a node of mode 5 (Sec. 2.3, Fig. 2.4), and
masses at 50/450 mm alone would push that node onto the actuators.
"""

from __future__ import annotations

__all__ = [
    "ADDED_MASS_PER_LENGTH_KG_M",
    "DENSITY_KG_M3",
    "MASS_CLAMP_KG",
    "MASS_MIDDLE_KG",
    "MASS_OUTER_KG",
    "SPRING_K_ROT_NM_RAD",
    "SPRING_K_TRANS_N_M",
    "SPRING_POSITIONS_M",
    "YOUNGS_MODULUS_PA",
]

YOUNGS_MODULUS_PA = 194.8e9
"""Effective Young's modulus in Pa (handbook steel 190-210 GPa); fitted."""
DENSITY_KG_M3 = 7850.0
"""Steel density (handbook)."""
ADDED_MASS_PER_LENGTH_KG_M = 0.0126
"""Non-structural distributed mass in kg/m (about 6 g over the beam: cables, adhesive); fitted."""
MASS_OUTER_KG = 0.0167
"""Moving mass at 50 mm and at 450 mm (coil of a1/a3 plus target of s1/s3) in kg; fitted."""
MASS_MIDDLE_KG = 0.0355
"""Moving mass at 250 mm (coil of a2 plus target of s2, larger clamp) in kg; fitted."""
SPRING_POSITIONS_M = (0.0165, 0.4835)
"""Positions of the two leaf springs in m (near the beam ends, Fig. 2.1b); fitted."""
MASS_CLAMP_KG = 0.0182
"""Mass of each leaf-spring clamp (at the spring positions) in kg; fitted."""
SPRING_K_TRANS_N_M = 113.9
"""Translational stiffness per leaf spring in N/m (translation suspension mode ~4.5 Hz)."""
SPRING_K_ROT_NM_RAD = 10.21
"""Rotational stiffness per leaf spring in N m/rad (rotation suspension mode ~10 Hz)."""
