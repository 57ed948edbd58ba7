"""jaxgear: differentiable dynamics of planetary gear stages with a flexible ring gear.

Implements Zhao, Shen, Shang & Li, "Analysis of the Load Sharing of the
Flexible Ring Gear Planetary Gear Train", PNTIM 2019, in JAX.
"""

import importlib.metadata

from ._beam import RingSection as RingSection
from ._beam import arc_compliance as arc_compliance
from ._beam import bolted_ring_compliance as bolted_ring_compliance
from ._beam import free_ring_response as free_ring_response
from ._beam import transfer_matrix as transfer_matrix
from ._geometry import MeshGeometry as MeshGeometry
from ._geometry import PlanetaryGears as PlanetaryGears
from ._geometry import SpurGear as SpurGear
from ._geometry import contact_radii as contact_radii
from ._geometry import contact_ratio as contact_ratio
from ._geometry import involute as involute
from ._geometry import mesh_geometry as mesh_geometry
from ._geometry import mesh_phases as mesh_phases
from ._material import Material as Material
from ._material import steel as steel
from ._mesh import MeshStiffness as MeshStiffness
from ._mesh import SleeveStudy as SleeveStudy
from ._mesh import mean_mesh_stiffness as mean_mesh_stiffness
from ._mesh import mesh_stiffness as mesh_stiffness
from ._mesh import mesh_stiffness_at as mesh_stiffness_at
from ._mesh import ring_structural_stiffness as ring_structural_stiffness
from ._mesh import sleeve_study as sleeve_study
from ._mesh import with_sleeve_thickness as with_sleeve_thickness
from ._ring import RingStructure as RingStructure
from ._ring import ring_sections as ring_sections
from ._ring import ring_structural_compliance as ring_structural_compliance
from ._stiffness import hertz_compliance as hertz_compliance
from ._stiffness import pair_stiffness as pair_stiffness
from ._stiffness import sainsot_coefficient as sainsot_coefficient
from ._stiffness import tooth_compliances as tooth_compliances
from ._system import PAPER_ASSUMPTIONS as PAPER_ASSUMPTIONS
from ._system import Assumption as Assumption
from ._system import PlanetarySystem as PlanetarySystem
from ._system import paper_system as paper_system

try:
    __version__ = importlib.metadata.version("jaxgear")
except importlib.metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"
