"""The kernel's state, parameter pack and diagnostics, declared once with names and units.

Each table lists one array's slots in order: the slot's constant (``S_X`` indexes the state,
``P_RHO0`` the packed scalars, ``D_THRUST`` a diagnostics row, ``M_AX`` the added mass's memory
in the state), a short name (failure reports print it), its SI unit (radians for angles; "1"
for a pure number, a flag, a code or a count) and its meaning.  The integer constants below
are written out, one per slot, because the compiled kernel reads them as module-level
integers; tests/test_layout.py checks each against its row.  The counts are the tables'
lengths.

A record row is the time, the ``N_STATE`` state variables and the ``N_DIAG`` diagnostics
(then, with the unsteady model, its lag states and the added mass's memory; in 3-D the
``SIXDOF`` slots, whose ``S3_*`` constants index the whole state: ``kernel.record_width``).  ``params`` bounds a flight's steps by the memory its record takes.
This module imports nothing of the core, so both ``params`` and the kernel can import it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Slot:
    """One slot of a kernel array: its constant, short name, SI unit and meaning."""

    const: str
    name: str
    unit: str
    description: str


#: The state of one bird (world frame X forward/back, Y up), in the kernel's order.
STATE: tuple[Slot, ...] = (
    Slot("S_X", "x", "m", "Position of the cg, world X (horizontal)"),
    Slot("S_Y", "y", "m", "Position of the cg, world Y (up): the altitude"),
    Slot("S_VX", "vx", "m/s", "Ground velocity, world X"),
    Slot("S_VY", "vy", "m/s", "Ground velocity, world Y"),
    Slot("S_TH", "body angle", "rad", "Body angle (pitch) from the horizontal, nose up"),
    Slot("S_DTH", "body rate", "rad/s", "Pitch rate of the body"),
    Slot(
        "S_ZC",
        "sweep control",
        "rad",
        "Controlled sweep of the secondaries (the sweep model's servo)",
    ),
    Slot("S_DZC", "sweep control rate", "rad/s", "Rate of the controlled sweep"),
    Slot(
        "S_EFF",
        "effort",
        "1",
        "Flapping effort, 0 to 1, scaling the beat about the held pose (below 0: the air brake; energy control only)",
    ),
    Slot("S_DEFF", "effort rate", "1/s", "Rate of the flapping effort"),
)

#: The scalars a scenario is packed into (``kernel.pack_given``), in the kernel's order.
PARAMS: tuple[Slot, ...] = (
    Slot("P_RHO0", "sea-level density", "kg/m^3", "Air density at sea level"),
    Slot("P_T0", "sea-level temperature", "K", "Air temperature at sea level"),
    Slot("P_POLY", "polytropic exponent", "1", "Exponent of the polytropic atmosphere"),
    Slot("P_RGAS", "gas constant", "J/(kg K)", "Specific gas constant of air"),
    Slot("P_G", "gravity", "m/s^2", "Acceleration of gravity"),
    Slot("P_MASS", "mass", "kg", "Mass of the whole bird"),
    Slot("P_MBH", "body and head mass", "kg", "Mass of the body and head (the wings' apart)"),
    Slot("P_XBH", "body and head cg x", "m", "Body-frame X of the body and head's centre of mass"),
    Slot("P_YBH", "body and head cg y", "m", "Body-frame Y of the body and head's centre of mass"),
    Slot(
        "P_IBH",
        "body and head inertia",
        "kg m^2",
        "Pitch inertia of the body and head about their centre of mass",
    ),
    Slot("P_SIGMA", "lift slope", "1/rad", "Lift-curve slope of a section"),
    Slot("P_ALPHA0", "zero-lift angle", "rad", "Zero-lift angle of attack of a section"),
    Slot("P_STALL", "stall", "1", "Flag: 1 the section lift stalls at P_CLMAX, 0 linear"),
    Slot("P_CLMAX", "max lift coefficient", "1", "Greatest section lift coefficient (with stall)"),
    Slot("P_KIND", "induced-drag factor", "1", "1 / (pi e AR), 0 without induced drag"),
    Slot(
        "P_CDA",
        "body drag area",
        "m^2",
        "Body drag coefficient times frontal area, 0 without body drag (O5)",
    ),
    Slot("P_MODEL", "control model", "1", "Code of the control model (control.MODEL_IDS)"),
    Slot(
        "P_KPM",
        "moment kp",
        "1/s^2",
        "Proportional gain of the moment model's servo, over the inertia (Eq. 11)",
    ),
    Slot(
        "P_KDM",
        "moment kd",
        "1/s",
        "Derivative gain of the moment model's servo, over the inertia (Eq. 11)",
    ),
    Slot("P_KPS", "sweep kp", "1/s^2", "Proportional gain of the sweep servo (Eq. 13)"),
    Slot("P_KDS", "sweep kd", "1/s", "Derivative gain of the sweep servo (Eq. 13)"),
    Slot("P_E", "cg shift E", "m", "E of Eq. 14"),
    Slot("P_F", "cg shift F", "m", "F of Eq. 14"),
    Slot("P_G14", "cg shift G", "m/s", "G of Eq. 14"),
    Slot("P_L", "cg shift limit", "m", "L of Eq. 14, the greatest shift"),
    Slot("P_HEADING", "heading", "1", "Direction of flight along world X: +1 or -1"),
    Slot("P_WX", "wind x", "m/s", "Steady wind, world X"),
    Slot("P_WY", "wind y", "m/s", "Steady wind, world Y"),
    Slot("P_TAIL", "tail", "1", "Flag: 1 the horizontal tail is on"),
    Slot("P_TAIL_X", "tail x", "m", "Body-frame X of the tail's centre of lift"),
    Slot("P_TAIL_Y", "tail y", "m", "Body-frame Y of the tail's centre of lift"),
    Slot("P_TAIL_K", "tail lift factor", "m^2", "(pi / 4) times the tail's span squared"),
    Slot("P_TAIL_CDS", "tail drag area", "m^2", "Tail profile drag coefficient times its area"),
    Slot(
        "P_TAIL_AMAX", "tail max angle", "rad", "Tail angle of attack beyond which its lift is held"
    ),
    Slot("P_TAIL_INC", "tail incidence", "rad", "Tail incidence to the body axis"),
    Slot("P_TAIL_DW", "downwash gradient", "1", "d epsilon / d alpha at the tail"),
    Slot("P_ZLIM", "sweep stops", "1", "Flag: 1 the controlled sweep has joint stops"),
    Slot("P_ZLO", "sweep stop low", "rad", "Low joint stop of the controlled sweep"),
    Slot("P_ZHI", "sweep stop high", "rad", "High joint stop of the controlled sweep"),
    Slot("P_EFFORT", "energy control", "1", "Flag: 1 under energy control (the effort is a state)"),
    Slot("P_EOMEGA", "effort omega", "rad/s", "Natural frequency of the effort's actuator"),
    Slot("P_BRAKE_DCD", "brake drag", "1", "Profile drag added at effort -1 (the air brake, O6)"),
    Slot("P_UNSTEADY", "unsteady", "1", "Flag: 1 the unsteady strip theory (O7)"),
    Slot(
        "P_NEXTRA",
        "extra states",
        "1",
        "Count of states after the body's: lag states and added-mass memory",
    ),
    Slot("P_LA1", "lag A1", "1", "Amplitude of the first lag term"),
    Slot("P_LB1", "lag b1", "1", "Rate of the first lag term, per 2U/c"),
    Slot("P_LA2", "lag A2", "1", "Amplitude of the second lag term"),
    Slot("P_LB2", "lag b2", "1", "Rate of the second lag term, per 2U/c"),
    Slot("P_LA3", "lag A3", "1", "Amplitude of the third lag term"),
    Slot("P_LB3", "lag b3", "1", "Rate of the third lag term, per 2U/c"),
    Slot("P_ETA", "suction efficiency", "1", "Leading-edge suction efficiency"),
    Slot("P_CDCF", "crossflow drag", "1", "Crossflow drag coefficient of a section"),
    Slot("P_AMASS", "added mass", "1", "Flag: 1 the air's added mass acts on the bird"),
    Slot(
        "P_SATT", "attitude loop", "1", "Flag: 1 the sweep model's attitude loop (energy control)"
    ),
    Slot("P_ZFF", "trim sweep", "rad", "The attitude loop's trim sweep, set each control cycle"),
    Slot("P_KQ", "rate gain", "s", "The attitude loop's sweep per body rate, K_q"),
    Slot("P_SV0", "loop speed", "m/s", "Airspeed at which the attitude loop's gains hold as given"),
    Slot(
        "P_ZCLO", "sweep command low", "rad", "Least sweep command with the normal sign of control"
    ),
    Slot(
        "P_AREV",
        "reversal angle",
        "rad",
        "Body angle of attack below which the sweep's moment reverses: the attitude loop then commands the back stop",
    ),
    Slot("P_SIXDOF", "six degrees of freedom", "1", "Flag: 1 the body is a rigid body in 3-D"),
    Slot(
        "P_IXX",
        "body and head roll inertia",
        "kg m^2",
        "Roll inertia (about body x) of the body and head about their centre of mass",
    ),
    Slot(
        "P_IYY",
        "body and head yaw inertia",
        "kg m^2",
        "Yaw inertia (about body y) of the body and head about their centre of mass",
    ),
    Slot(
        "P_IXY",
        "body and head product of inertia",
        "kg m^2",
        "Product of inertia I_xy = -integral x y dm of the body and head about their centre of mass",
    ),
    Slot("P_ROLL0", "initial roll", "rad", "Roll at t = 0 (the hand-crafted model holds it)"),
    Slot(
        "P_YAW0",
        "initial yaw",
        "rad",
        "Yaw at t = 0 from the heading (the hand-crafted model holds it)",
    ),
    Slot("P_ASYM", "asymmetry", "1", "Flag: 1 the left and right wings differ (P_DB_R to P_DT_L)"),
    Slot("P_DB_R", "dihedral offset right", "rad", "Dihedral added to the right wing"),
    Slot("P_DB_L", "dihedral offset left", "rad", "Dihedral added to the left wing"),
    Slot("P_DZ_R", "sweep offset right", "rad", "Sweep added to the right wing"),
    Slot("P_DZ_L", "sweep offset left", "rad", "Sweep added to the left wing"),
    Slot("P_DT_R", "twist offset right", "rad", "Twist added to every right-wing section"),
    Slot("P_DT_L", "twist offset left", "rad", "Twist added to every left-wing section"),
    Slot(
        "P_DA_R",
        "beat amplitude change right",
        "1",
        "Right wing's beat amplitude factor less 1 (its dihedral excursion about P_BMEAN)",
    ),
    Slot("P_DA_L", "beat amplitude change left", "1", "Left wing's beat amplitude factor less 1"),
    Slot("P_BMEAN", "beat mean dihedral", "rad", "Mean dihedral of the secondaries over the beat"),
    Slot(
        "P_BMEANP",
        "beat reference dihedral primaries",
        "rad",
        "The primaries' dihedral at the secondaries' mean: their excursion's reference",
    ),
    Slot(
        "P_TAIL_TWIST",
        "tail twist",
        "rad",
        "Tail turned about the body axis, right side down positive (3-D only)",
    ),
    Slot(
        "P_ROLL_LOOP",
        "roll loop",
        "1",
        "Flag: 1 the bank servo holds P_BANK (3-D only); 2 as 1, the yaw damper following "
        "the turn's yaw rate (course control)",
    ),
    Slot(
        "P_BANK",
        "bank command",
        "rad",
        "Roll angle the bank servo holds, right wing down positive (set each control cycle)",
    ),
    Slot(
        "P_K_PHI",
        "bank gain",
        "1",
        "Differential twist (left wing up, right down) per radian of roll error",
    ),
    Slot("P_K_ROLLRATE", "roll rate gain", "s", "Differential twist per rad/s of roll rate"),
    Slot("P_DT_MAX", "twist authority", "rad", "Greatest differential twist the servo commands"),
    Slot(
        "P_K_BETA",
        "sideslip gain",
        "1",
        "Yaw damper: differential sweep (left wing back) per radian of sideslip, taken off",
    ),
    Slot(
        "P_K_YAWRATE", "yaw rate gain", "s", "Yaw damper: differential sweep per rad/s of yaw rate"
    ),
    Slot(
        "P_K_ROLLYAW",
        "roll-yaw interconnect",
        "s",
        "Yaw damper: differential sweep per rad/s of roll rate (cancels the roll rate's adverse yaw)",
    ),
    Slot(
        "P_YAW_SCHED",
        "sweep effect of the beat",
        "1",
        "The beating wing's yaw per differential sweep over the held wing's, less 1: the yaw damper's gains are divided by 1 + w times it (w the beat weight)",
    ),
    Slot(
        "P_DZ_MAX", "sweep authority", "rad", "Greatest differential sweep the yaw damper commands"
    ),
    Slot(
        "P_ROCK_V",
        "rocking's speed",
        "m/s",
        "Yaw damper: the airspeed the beat's roll rocking in a sideslip was measured at (0: none, a held wing)",
    ),
    Slot(
        "P_ROCK_A1",
        "rocking, cos 1",
        "1/s",
        "The beat's roll rocking per rad of sideslip over the beat clock (roll_control.rocking): its first harmonic's cosine part",
    ),
    Slot("P_ROCK_B1", "rocking, sin 1", "1/s", "The rocking's first harmonic, sine part"),
    Slot("P_ROCK_A2", "rocking, cos 2", "1/s", "The rocking's second harmonic, cosine part"),
    Slot("P_ROCK_B2", "rocking, sin 2", "1/s", "The rocking's second harmonic, sine part"),
    Slot("P_ROCK_A3", "rocking, cos 3", "1/s", "The rocking's third harmonic, cosine part"),
    Slot("P_ROCK_B3", "rocking, sin 3", "1/s", "The rocking's third harmonic, sine part"),
    Slot(
        "P_ROCK_E2",
        "rocking at effort 0.2",
        "1",
        "The rocking's amplitude at effort 0.2 over the full beat's",
    ),
    Slot("P_ROCK_E4", "rocking at effort 0.4", "1", "The same at effort 0.4"),
    Slot("P_ROCK_E7", "rocking at effort 0.7", "1", "The same at effort 0.7"),
    Slot(
        "P_ROCK_S1",
        "rocking taken out, 1.25 V",
        "1",
        "The share of the rocking the yaw damper's roll-rate term does not read at 1.25 times the design speed (0 at it; roll_control.rocking_schedule)",
    ),
    Slot("P_ROCK_S2", "rocking taken out, 1.5 V", "1", "The same at 1.5 times the design speed"),
    Slot(
        "P_ROLL_SCHED",
        "twist's beat ratio",
        "1",
        "The beating wing's roll per differential twist over the held wing's, less 1: the bank servo's gains are scheduled by it (roll_control._twist_schedule; 0 for none)",
    ),
    Slot(
        "P_ROLL_WREF",
        "bank servo's cruise weight",
        "1",
        "The beat weight of level flight at the design speed: above it the bank servo's gains grow as the twist's roll falls",
    ),
)

#: The rigid body's further state in 3-D (``P_SIXDOF``), kept after the planar ``N_STATE``
#: slots (whose ``S_DTH`` is then the pitch rate about body z and ``S_TH`` the pitch read from
#: the attitude).  The constants are indices into the whole state.
SIXDOF: tuple[Slot, ...] = (
    Slot("S3_Z", "z", "m", "Position of the cg, world Z (to the right of a bird flying toward +X)"),
    Slot("S3_VZ", "vz", "m/s", "Ground velocity, world Z"),
    Slot("S3_QW", "attitude qw", "1", "Attitude quaternion, scalar part (body to world)"),
    Slot("S3_QX", "attitude qx", "1", "Attitude quaternion, x part"),
    Slot("S3_QY", "attitude qy", "1", "Attitude quaternion, y part"),
    Slot("S3_QZ", "attitude qz", "1", "Attitude quaternion, z part"),
    Slot("S3_P", "roll rate", "rad/s", "Body rate about body x (roll rate p, right wing down)"),
    Slot("S3_R", "yaw rate", "rad/s", "Body rate about body y (yaw rate r, nose left)"),
)

#: The diagnostics recorded with each state, in the kernel's order.
DIAGS: tuple[Slot, ...] = (
    Slot("D_THRUST", "thrust", "N", "Aerodynamic force along the flight path (Eq. 1)"),
    Slot("D_NORMAL", "normal force", "N", "Aerodynamic force normal to the flight path (Eq. 2)"),
    Slot(
        "D_MOMENT",
        "moment",
        "N m",
        "Pitching moment about the cg, nose up (Eq. 6; the moment model: its servo's, Eq. 11)",
    ),
    Slot("D_BS", "dihedral secondaries", "rad", "Dihedral of the secondaries"),
    Slot("D_BP", "dihedral primaries", "rad", "Dihedral of the primaries"),
    Slot("D_ZS", "sweep secondaries", "rad", "Sweep of the secondaries"),
    Slot("D_ZP", "sweep primaries", "rad", "Sweep of the primaries"),
    Slot("D_TS", "twist secondaries", "rad", "Twist of the secondaries"),
    Slot("D_TP", "twist primaries", "rad", "Twist of the primaries"),
    Slot("D_STROKE", "stroke", "1", "Code of the stroke: 0 none, 1 down, 2 up"),
    Slot("D_PHASE", "phase", "1", "Index into the scenario's phases"),
    Slot("D_CLIMB", "climb angle", "rad", "Climb angle of the air path"),
    Slot("D_AIRSPEED", "airspeed", "m/s", "Speed through the air"),
    Slot("D_AX", "acceleration x", "m/s^2", "Acceleration of the cg, world X"),
    Slot("D_AY", "acceleration y", "m/s^2", "Acceleration of the cg, world Y"),
    Slot("D_DDTH", "pitch acceleration", "rad/s^2", "Angular acceleration of the body"),
    Slot("D_FLAP", "flap weight", "1", "Weight of the beat, 0 held pose to 1 full beat"),
    Slot("D_INERTIA", "pitch inertia", "kg m^2", "Pitch inertia of the bird about its cg"),
    Slot("D_XCG", "cg x", "m", "Body-frame X of the cg"),
    Slot("D_YCG", "cg y", "m", "Body-frame Y of the cg"),
    Slot("D_RHO", "density", "kg/m^3", "Air density at the bird's altitude"),
    Slot(
        "D_AERO_MOMENT",
        "aerodynamic moment",
        "N m",
        "Pitching moment of the air about the cg (Eq. 6, with the tail)",
    ),
    Slot("D_TAIL_MOMENT", "tail moment", "N m", "Pitching moment of the tail about the cg"),
    Slot("D_POWER", "power", "W", "The beat's mechanical power: the work the wings do on the air"),
    Slot("D_WING_LIFT", "wing lift", "N", "One wing's force normal to the flight path"),
    Slot("D_WING_DRAG", "wing drag", "N", "One wing's force against the flight path"),
)

#: The unsteady model's added-mass memory of the last step, kept in the state after the lag
#: states (offsets from its start), so a flight run in pieces is the flight run at once.
MEMORY: tuple[Slot, ...] = (
    Slot(
        "M_AX",
        "acceleration x",
        "m/s^2",
        "The added mass's acceleration, world X, for the next step's predictor",
    ),
    Slot("M_AY", "acceleration y", "m/s^2", "The added mass's acceleration, world Y"),
    Slot("M_ATH", "pitch acceleration", "rad/s^2", "The added mass's angular acceleration"),
    Slot("M_JXX", "dIx/dvx", "kg", "Velocity Jacobian of the air's impulse: X by vx"),
    Slot("M_JXY", "dIx/dvy", "kg", "Velocity Jacobian of the air's impulse: X by vy"),
    Slot("M_JYX", "dIy/dvx", "kg", "Velocity Jacobian of the air's impulse: Y by vx"),
    Slot("M_JYY", "dIy/dvy", "kg", "Velocity Jacobian of the air's impulse: Y by vy"),
    Slot("M_IX", "impulse x", "N s", "The air's impulse at the step's end, world X"),
    Slot("M_IY", "impulse y", "N s", "The air's impulse at the step's end, world Y"),
    Slot("M_IM", "angular impulse", "N m s", "The air's angular impulse at the step's end"),
    Slot("M_VALID", "valid", "1", "Flag: 1 the memory holds values"),
)

# The slots' constants (tests/test_layout.py: each is its row's index).
S_X = 0
S_Y = 1
S_VX = 2
S_VY = 3
S_TH = 4
S_DTH = 5
S_ZC = 6
S_DZC = 7
S_EFF = 8
S_DEFF = 9

P_RHO0 = 0
P_T0 = 1
P_POLY = 2
P_RGAS = 3
P_G = 4
P_MASS = 5
P_MBH = 6
P_XBH = 7
P_YBH = 8
P_IBH = 9
P_SIGMA = 10
P_ALPHA0 = 11
P_STALL = 12
P_CLMAX = 13
P_KIND = 14
P_CDA = 15
P_MODEL = 16
P_KPM = 17
P_KDM = 18
P_KPS = 19
P_KDS = 20
P_E = 21
P_F = 22
P_G14 = 23
P_L = 24
P_HEADING = 25
P_WX = 26
P_WY = 27
P_TAIL = 28
P_TAIL_X = 29
P_TAIL_Y = 30
P_TAIL_K = 31
P_TAIL_CDS = 32
P_TAIL_AMAX = 33
P_TAIL_INC = 34
P_TAIL_DW = 35
P_ZLIM = 36
P_ZLO = 37
P_ZHI = 38
P_EFFORT = 39
P_EOMEGA = 40
P_BRAKE_DCD = 41
P_UNSTEADY = 42
P_NEXTRA = 43
P_LA1 = 44
P_LB1 = 45
P_LA2 = 46
P_LB2 = 47
P_LA3 = 48
P_LB3 = 49
P_ETA = 50
P_CDCF = 51
P_AMASS = 52
P_SATT = 53
P_ZFF = 54
P_KQ = 55
P_SV0 = 56
P_ZCLO = 57
P_AREV = 58
P_SIXDOF = 59
P_IXX = 60
P_IYY = 61
P_IXY = 62
P_ROLL0 = 63
P_YAW0 = 64
P_ASYM = 65
P_DB_R = 66
P_DB_L = 67
P_DZ_R = 68
P_DZ_L = 69
P_DT_R = 70
P_DT_L = 71
P_DA_R = 72
P_DA_L = 73
P_BMEAN = 74
P_BMEANP = 75
P_TAIL_TWIST = 76
P_ROLL_LOOP = 77
P_BANK = 78
P_K_PHI = 79
P_K_ROLLRATE = 80
P_DT_MAX = 81
P_K_BETA = 82
P_K_YAWRATE = 83
P_K_ROLLYAW = 84
P_YAW_SCHED = 85
P_DZ_MAX = 86
P_ROCK_V = 87
P_ROCK_A1 = 88
P_ROCK_B1 = 89
P_ROCK_A2 = 90
P_ROCK_B2 = 91
P_ROCK_A3 = 92
P_ROCK_B3 = 93
P_ROCK_E2 = 94
P_ROCK_E4 = 95
P_ROCK_E7 = 96
P_ROCK_S1 = 97
P_ROCK_S2 = 98
P_ROLL_SCHED = 99
P_ROLL_WREF = 100

S3_Z = 10
S3_VZ = 11
S3_QW = 12
S3_QX = 13
S3_QY = 14
S3_QZ = 15
S3_P = 16
S3_R = 17

D_THRUST = 0
D_NORMAL = 1
D_MOMENT = 2
D_BS = 3
D_BP = 4
D_ZS = 5
D_ZP = 6
D_TS = 7
D_TP = 8
D_STROKE = 9
D_PHASE = 10
D_CLIMB = 11
D_AIRSPEED = 12
D_AX = 13
D_AY = 14
D_DDTH = 15
D_FLAP = 16
D_INERTIA = 17
D_XCG = 18
D_YCG = 19
D_RHO = 20
D_AERO_MOMENT = 21
D_TAIL_MOMENT = 22
D_POWER = 23
D_WING_LIFT = 24
D_WING_DRAG = 25

M_AX = 0
M_AY = 1
M_ATH = 2
M_JXX = 3
M_JXY = 4
M_JYX = 5
M_JYY = 6
M_IX = 7
M_IY = 8
M_IM = 9
M_VALID = 10

#: State variables of one bird.
N_STATE = len(STATE)
#: Further state slots of the rigid body in 3-D.
N_SIXDOF = len(SIXDOF)
#: Packed scalars.
N_P = len(PARAMS)
#: Diagnostics recorded with each state.
N_DIAG = len(DIAGS)
#: Slots of the added mass's memory.
N_AM = len(MEMORY)
#: Lag states of the unsteady model per station (one wing: the other mirrors it in the
#: plane), kept in the state after its ``N_STATE`` body variables, before the memory.
N_LAG = 3
#: Width of a record row without the unsteady model's extra states: t, state, diagnostics.
N_REC = 1 + N_STATE + N_DIAG
