"""jaxgear: differentiable dynamics of planetary gear stages with a flexible ring gear.

Implements Zhao, Shen, Shang & Li, "Analysis of the Load Sharing of the
Flexible Ring Gear Planetary Gear Train", PNTIM 2019, in JAX.

The implementation runs one way, ground to top, in private subpackages:
`_core` (checks, types, small numerics, `STATUS`) → `_gears` (material,
involute gear, planetary set, contact path, tooth and mesh stiffness) →
`_ring` (curved beam, bolted rim and sleeve) → `_system` (member parameter
sets, `PlanetarySystem`, its mesh stiffness, presets, named parameters) →
`_dynamics` (matrices, model, modes, time grid, transient and periodic
solves) → `_analysis` (coefficients, design evaluation, sensitivity, ring
response) → `_studies` (sweeps, tolerance studies, speed sweeps) → `_design`
(design terms, optimisers, Pareto fronts) and `_paper` (Table II) → `plots`,
`cli`. This module is the only public surface.
"""

import importlib.metadata

from ._analysis.coefficients import LoadSharing as LoadSharing
from ._analysis.coefficients import coefficients as coefficients
from ._analysis.coefficients import load_sharing as load_sharing
from ._analysis.evaluate import OUTPUTS as OUTPUTS
from ._analysis.ring_response import ring_deflection as ring_deflection
from ._analysis.ring_response import ring_mesh_stiffness as ring_mesh_stiffness
from ._analysis.ring_response import ring_stress as ring_stress
from ._analysis.ring_response import ring_stress_at as ring_stress_at
from ._analysis.sensitivity import Sensitivity as Sensitivity
from ._analysis.sensitivity import finite_difference as finite_difference
from ._analysis.sensitivity import sensitivity as sensitivity
from ._core.cache import enable_compilation_cache as enable_compilation_cache
from ._core.program import compiler_options as compiler_options
from ._core.status import DESIGN_STATUS as DESIGN_STATUS
from ._core.status import STATUS as STATUS
from ._core.status import status_name as status_name
from ._design.calibrate import Calibration as Calibration
from ._design.calibrate import calibrate as calibrate
from ._design.constrained import optimise as optimise
from ._design.pareto import ParetoFront as ParetoFront
from ._design.pareto import pareto as pareto
from ._design.result import DesignResult as DesignResult
from ._design.terms import Coefficient as Coefficient
from ._design.terms import ContactMargin as ContactMargin
from ._design.terms import FrequencyMargin as FrequencyMargin
from ._design.terms import Limit as Limit
from ._design.terms import RimStress as RimStress
from ._design.terms import RingDeflection as RingDeflection
from ._design.terms import RingMeshStiffness as RingMeshStiffness
from ._design.terms import RobustCoefficient as RobustCoefficient
from ._design.terms import SleeveMass as SleeveMass
from ._design.terms import SleeveStress as SleeveStress
from ._design.terms import Term as Term
from ._dynamics.campbell import Campbell as Campbell
from ._dynamics.campbell import Crossing as Crossing
from ._dynamics.campbell import campbell as campbell
from ._dynamics.grid import fundamental_period as fundamental_period
from ._dynamics.grid import jump_phases as jump_phases
from ._dynamics.grid import time_grid as time_grid
from ._dynamics.methods import AbstractMethod as AbstractMethod
from ._dynamics.model import PlanetaryModel as PlanetaryModel
from ._dynamics.modes import Modes as Modes
from ._dynamics.modes import modes as modes
from ._dynamics.periodic import Periodic as Periodic
from ._dynamics.runge_kutta import StagedTsit5 as StagedTsit5
from ._dynamics.simulate import simulate as simulate
from ._dynamics.simulation import Simulation as Simulation
from ._dynamics.transient import Transient as Transient
from ._gears.contact import MeshGeometry as MeshGeometry
from ._gears.cutters import ShaperCutter as ShaperCutter
from ._gears.gear import SpurGear as SpurGear
from ._gears.material import Material as Material
from ._gears.material import steel as steel
from ._gears.mesh import pair_stiffness as pair_stiffness
from ._gears.phasing import mesh_phases as mesh_phases
from ._gears.planetary import PlanetaryGears as PlanetaryGears
from ._gears.planetary import contact_ratio as contact_ratio
from ._gears.planetary import mesh_geometry as mesh_geometry
from ._gears.profile import Fillet as Fillet
from ._gears.profile import ToothProfile as ToothProfile
from ._gears.profile import fillet as fillet
from ._gears.profile import tooth_profile as tooth_profile
from ._gears.tooth import ToothModel as ToothModel
from ._gears.tooth import tooth_compliances as tooth_compliances
from ._io.keys import DesignFileError as DesignFileError
from ._io.read import load_design as load_design
from ._io.read import override_design as override_design
from ._io.write import design_to_toml as design_to_toml
from ._io.write import save_design as save_design
from ._paper.paper_table import HYPOTHESES as HYPOTHESES
from ._paper.paper_table import PAPER_TABLE_II as PAPER_TABLE_II
from ._paper.paper_table import TableII as TableII
from ._paper.paper_table import paper_table as paper_table
from ._ring.models import AbstractRingModel as AbstractRingModel
from ._ring.models import PaperRingModel as PaperRingModel
from ._ring.models import SolidRingModel as SolidRingModel
from ._ring.stress import RingStress as RingStress
from ._ring.structure import RingStructure as RingStructure
from ._studies.chunks import host_cores as host_cores
from ._studies.speed import SPEED_OUTPUTS as SPEED_OUTPUTS
from ._studies.speed import SpeedSweep as SpeedSweep
from ._studies.speed import speed_sweep as speed_sweep
from ._studies.sweep import SweepTable as SweepTable
from ._studies.sweep import sweep as sweep
from ._studies.tolerance import Tolerance as Tolerance
from ._studies.tolerance import ToleranceStudy as ToleranceStudy
from ._studies.tolerance import robust_coefficient as robust_coefficient
from ._studies.tolerance import tolerance_study as tolerance_study
from ._system.budget import BUDGET_PARTS as BUDGET_PARTS
from ._system.budget import ComplianceBudget as ComplianceBudget
from ._system.budget import compliance_budget as compliance_budget
from ._system.errors import ErrorModel as ErrorModel
from ._system.kinematics import carrier_speed as carrier_speed
from ._system.kinematics import mesh_period as mesh_period
from ._system.kinematics import nominal_mesh_force as nominal_mesh_force
from ._system.lumped_stage import LumpedStage as LumpedStage
from ._system.lumped_stage import lumped_stage as lumped_stage
from ._system.members import CentralMember as CentralMember
from ._system.members import OperatingPoint as OperatingPoint
from ._system.members import PlanetMember as PlanetMember
from ._system.members import StageDynamics as StageDynamics
from ._system.presets import PAPER_ASSUMPTIONS as PAPER_ASSUMPTIONS
from ._system.presets import Assumption as Assumption
from ._system.presets import lin_parker_1999 as lin_parker_1999
from ._system.presets import paper_system as paper_system
from ._system.registry import PARAMETERS as PARAMETERS
from ._system.registry import Parameter as Parameter
from ._system.registry import get_parameter as get_parameter
from ._system.registry import replace as replace
from ._system.stiffness import MeshStiffness as MeshStiffness
from ._system.stiffness import SleeveStudy as SleeveStudy
from ._system.stiffness import mean_mesh_stiffness as mean_mesh_stiffness
from ._system.stiffness import mesh_stiffness as mesh_stiffness
from ._system.stiffness import mesh_stiffness_at as mesh_stiffness_at
from ._system.stiffness import ring_structural_stiffness as ring_structural_stiffness
from ._system.stiffness import sleeve_study as sleeve_study
from ._system.system import PlanetarySystem as PlanetarySystem

__all__ = [
    "AbstractMethod",
    "Assumption",
    "BUDGET_PARTS",
    "calibrate",
    "Calibration",
    "Campbell",
    "campbell",
    "carrier_speed",
    "CentralMember",
    "Coefficient",
    "coefficients",
    "compiler_options",
    "compliance_budget",
    "ComplianceBudget",
    "contact_ratio",
    "ContactMargin",
    "Crossing",
    "DESIGN_STATUS",
    "design_to_toml",
    "DesignFileError",
    "DesignResult",
    "enable_compilation_cache",
    "ErrorModel",
    "Fillet",
    "fillet",
    "finite_difference",
    "FrequencyMargin",
    "fundamental_period",
    "get_parameter",
    "host_cores",
    "HYPOTHESES",
    "jump_phases",
    "Limit",
    "lin_parker_1999",
    "load_design",
    "load_sharing",
    "LoadSharing",
    "lumped_stage",
    "LumpedStage",
    "Material",
    "mean_mesh_stiffness",
    "mesh_geometry",
    "mesh_period",
    "mesh_phases",
    "mesh_stiffness",
    "mesh_stiffness_at",
    "MeshGeometry",
    "MeshStiffness",
    "Modes",
    "modes",
    "nominal_mesh_force",
    "OperatingPoint",
    "optimise",
    "OUTPUTS",
    "override_design",
    "pair_stiffness",
    "PAPER_ASSUMPTIONS",
    "paper_system",
    "paper_table",
    "PAPER_TABLE_II",
    "Parameter",
    "PARAMETERS",
    "pareto",
    "ParetoFront",
    "Periodic",
    "PlanetaryGears",
    "PlanetaryModel",
    "PlanetarySystem",
    "PlanetMember",
    "replace",
    "RimStress",
    "ring_deflection",
    "ring_mesh_stiffness",
    "ring_stress",
    "ring_stress_at",
    "ring_structural_stiffness",
    "RingDeflection",
    "RingMeshStiffness",
    "RingStress",
    "RingStructure",
    "AbstractRingModel",
    "SolidRingModel",
    "PaperRingModel",
    "robust_coefficient",
    "RobustCoefficient",
    "save_design",
    "Sensitivity",
    "sensitivity",
    "ShaperCutter",
    "simulate",
    "Simulation",
    "sleeve_study",
    "status_name",
    "SleeveMass",
    "SleeveStress",
    "SleeveStudy",
    "SPEED_OUTPUTS",
    "speed_sweep",
    "SpeedSweep",
    "SpurGear",
    "StagedTsit5",
    "StageDynamics",
    "STATUS",
    "steel",
    "sweep",
    "SweepTable",
    "TableII",
    "Term",
    "time_grid",
    "Tolerance",
    "tolerance_study",
    "ToleranceStudy",
    "tooth_compliances",
    "tooth_profile",
    "ToothModel",
    "ToothProfile",
    "Transient",
    "__version__",
]

try:
    __version__ = importlib.metadata.version("jaxgear")
except importlib.metadata.PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"
