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
from ._design import Calibration as Calibration
from ._design import DesignResult as DesignResult
from ._design import calibrate as calibrate
from ._design import optimise as optimise
from ._design import ring_mesh_stiffness as ring_mesh_stiffness
from ._design import with_values as with_values
from ._geometry import MeshGeometry as MeshGeometry
from ._geometry import PlanetaryGears as PlanetaryGears
from ._geometry import SpurGear as SpurGear
from ._geometry import contact_radii as contact_radii
from ._geometry import contact_ratio as contact_ratio
from ._geometry import involute as involute
from ._geometry import mesh_geometry as mesh_geometry
from ._geometry import mesh_phases as mesh_phases
from ._lumped import LumpedStage as LumpedStage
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
from ._metrics import LoadSharing as LoadSharing
from ._metrics import coefficients as coefficients
from ._metrics import load_sharing as load_sharing
from ._metrics import smooth_max as smooth_max
from ._model import PlanetaryModel as PlanetaryModel
from ._model import carrier_speed as carrier_speed
from ._model import lumped_stage as lumped_stage
from ._model import mesh_period as mesh_period
from ._model import nominal_mesh_force as nominal_mesh_force
from ._modes import Modes as Modes
from ._modes import modes as modes
from ._paper import PAPER_TABLE_II as PAPER_TABLE_II
from ._paper import TableII as TableII
from ._paper import paper_table as paper_table
from ._parameters import CentralMember as CentralMember
from ._parameters import ErrorModel as ErrorModel
from ._parameters import OperatingPoint as OperatingPoint
from ._parameters import PlanetMember as PlanetMember
from ._parameters import StageDynamics as StageDynamics
from ._params import PARAMETERS as PARAMETERS
from ._params import get_parameter as get_parameter
from ._params import set_parameter as set_parameter
from ._periodic import spectral_radius as spectral_radius
from ._ring import RingStructure as RingStructure
from ._ring import ring_sections as ring_sections
from ._ring import ring_structural_compliance as ring_structural_compliance
from ._rk import StagedTsit5 as StagedTsit5
from ._sensitivity import Sensitivity as Sensitivity
from ._sensitivity import coefficient_function as coefficient_function
from ._sensitivity import finite_difference as finite_difference
from ._sensitivity import sensitivity as sensitivity
from ._solve import Simulation as Simulation
from ._solve import fundamental_period as fundamental_period
from ._solve import jump_phases as jump_phases
from ._solve import simulate as simulate
from ._solve import time_grid as time_grid
from ._stiffness import hertz_compliance as hertz_compliance
from ._stiffness import pair_stiffness as pair_stiffness
from ._stiffness import sainsot_coefficient as sainsot_coefficient
from ._stiffness import tooth_compliances as tooth_compliances
from ._sweep import SweepTable as SweepTable
from ._sweep import sweep as sweep
from ._system import PAPER_ASSUMPTIONS as PAPER_ASSUMPTIONS
from ._system import Assumption as Assumption
from ._system import PlanetarySystem as PlanetarySystem
from ._system import lin_parker_1999 as lin_parker_1999
from ._system import paper_system as paper_system

try:
    __version__ = importlib.metadata.version("jaxgear")
except importlib.metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"
