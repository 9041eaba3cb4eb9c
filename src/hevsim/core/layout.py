"""The one source of truth for the indices of states, parameters, log channels and status counts.

Everything is a plain integer constant so that numba folds it at compile time. The tuples of
names at the end give the Python layer the same order, with units for the log channels.
"""

from __future__ import annotations

# --- continuous states of the plant ---
X_INPUT_SPEED = 0  # input shaft (engine + flywheel + ISA + IVT input) [rad/s]
X_VEHICLE_SPEED = 1  # [m/s]
X_THROTTLE = 2  # engine torque fraction of full load, after the throttle lag [-]
X_RATIO = 3  # IVT ratio R_TX = w_out / w_in, after the ratio lag [-]
X_CLUTCH = 4  # clutch engagement 0..1, after the clutch lag [-]
X_BRAKE_TORQUE = 5  # friction brake torque at the wheels, after the brake lag [N m]
X_ISA_TORQUE = 6  # ISA torque on the crankshaft, after the torque lag [N m]
X_POLARISATION = 7  # battery polarisation voltage, Voc - V_terminal, after the voltage lag [V]
X_SOC = 8  # battery state of charge [-]
X_FUEL_MASS = 9  # fuel burnt [kg]
X_DISTANCE = 10  # distance driven [m]
# energy-audit integrals [J]
X_E_FUEL = 11  # fuel energy, lower heating value
X_E_ENGINE_LOSS = 12  # fuel energy not delivered as brake work, plus motoring friction
X_E_ENGINE_BRAKE = 13  # brake work of the engine, T_e * w (negative when dragged)
X_E_ACCESSORY = 14  # accessory load (mechanical or electrical)
X_E_IVT_LOSS = 15  # IVT loss torque * input speed
X_E_CLUTCH_LOSS = 16  # clutch slip
X_E_FINAL_DRIVE_LOSS = 17
X_E_BRAKES = 18  # friction brakes
X_E_AERO = 19
X_E_ROLLING = 20
X_E_GRADE = 21  # potential energy gained
X_E_ISA_LOSS = 22  # ISA and inverter losses
X_E_BATTERY_LOSS = 23  # resistive and coulombic losses
X_E_BATTERY_CHEMICAL = 24  # chemical energy drawn from the battery
X_E_ISA_MECHANICAL = 25  # ISA shaft work, T_isa * w
X_E_REGEN = 26  # electrical energy returned by the ISA while generating
# stepped automatic (appended, so the paper's indices stay)
X_TURBINE_SPEED = 27  # torque-converter turbine and gearbox input shaft [rad/s]
X_E_CONVERTER_LOSS = 28  # hydrodynamic loss of the open converter, T_p w_e - T_t w_t
X_E_GEARBOX_LOSS = 29  # gear mesh, bearing and pump loss of a stepped gearbox
X_E_SHIFT_LOSS = 30  # slip of the gearbox's shift clutches
X_E_TURBINE_KINETIC = 31  # kinetic energy of the turbine shaft, set at each communication point
# power-split (appended): X_INPUT_SPEED is the engine and carrier, X_ISA_TORQUE is MG2's
X_MG1_TORQUE = 32  # MG1 torque on the sun, after its torque lag [N m]
X_E_MG1_LOSS = 33  # MG1 and inverter losses
X_E_PLANETARY_LOSS = 34  # planetary gear mesh loss
X_E_MG1_KINETIC = 35  # kinetic energy of the sun and MG1 rotor, set at each communication point
# P2 hybrid (appended): engine shaft apart from the motor shaft, disconnect clutch K0
X_ENGINE_SPEED = 36  # engine crankshaft when K0 separates it from the motor shaft [rad/s]
X_K0 = 37  # K0 engagement 0..1, after its actuator lag [-]
X_E_K0_LOSS = 38  # K0 slip loss (and the kinetic energy lost when it locks)
X_E_ENGINE_KINETIC = 39  # kinetic energy of the engine shaft, set at each communication point
# series hybrid (appended): the generator on the genset shaft (X_INPUT_SPEED is the genset speed)
X_GEN_TORQUE = 40  # generator shaft torque, after its lag [N m] (negative generating)
X_E_GEN_LOSS = 41  # generator and inverter losses
X_E_GEN_ELECTRICAL = 42  # electrical energy the generator delivered to the DC bus (report only)
# engine thermal (appended): one lumped node of block, coolant and oil, and its heat flows [J]
# (a breakdown of X_E_ENGINE_LOSS, not sinks of the audit; none is error-controlled)
X_ENGINE_TEMP_K = 43  # engine block, coolant and oil temperature [K]
X_E_ENGINE_HEAT = 44  # heat into the block: the gases' share of the fuel power, and the friction
X_E_RADIATOR = 45  # heat the radiator rejects through the thermostat
X_E_ENGINE_TO_AMBIENT = 46  # natural convection and radiation from the engine to ambient
X_E_HEATER_CORE = 47  # heat the cabin heater core draws from the coolant
# battery thermal (appended): not error-controlled (above X_DISTANCE), it moves over minutes
X_BATTERY_TEMP_K = 48  # lumped cell temperature of the traction battery [K]
N_STATES = 49
#: the paper's states (0 .. X_E_REGEN): an architecture without the stepped automatic's appended
#: states integrates only these (``Architecture.n_states``)
N_PAPER_STATES = X_E_REGEN + 1
N_AUDIT_FIRST = X_E_FUEL

# --- algebraic outputs of one derivative evaluation (sensors and log) ---
A_ENGINE_TORQUE = 0  # [N m]
A_FUEL_RATE = 1  # [kg/s]
A_IVT_LOSS = 2  # [N m]
A_CLUTCH_TORQUE = 3  # [N m] at the IVT output
A_ISA_ELEC_POWER = 4  # [W]
A_BATTERY_POWER = 5  # [W] terminal
A_BATTERY_CURRENT = 6  # [A]
A_BATTERY_VOLTAGE = 7  # [V]
A_SLIP_SPEED = 8  # R * w_in - w_out [rad/s]
A_OUTPUT_MAX_TORQUE = 9  # T_max(R) of eq. (4) [N m]
A_RESISTANCE_FORCE = 10  # rolling + aero + grade + brakes [N]
# power-split (appended)
A_MG1_SPEED = 11  # sun and MG1 speed [rad/s]
A_MG2_SPEED = 12  # MG2 speed [rad/s]
A_MG1_ELEC_POWER = 13  # MG1 electrical power [W] (negative generating)
# P2 hybrid (appended)
A_K0_TORQUE = 14  # torque the K0 passes from the engine to the motor shaft [N m]
# series hybrid (appended)
A_GEN_ELEC_POWER = 15  # generator electrical power [W] (negative delivering to the bus)
# fast lock-up (appended): the fast fidelity holds the lock-up torque over its Heun step
A_LU_NEXT_TURBINE = 16  # turbine speed the step's second stage will be evaluated at [rad/s]
A_LU_NEXT_SPEED = 17  # vehicle speed the second stage will be evaluated at [m/s]
A_LU_HELD = 18  # lock-up torque of the step's first stage [N m]
# engine thermal (appended): the heat flows of the lumped engine node [W]
A_ENGINE_HEAT = 19  # into the block
A_RADIATOR_HEAT = 20  # out through the radiator
A_ENGINE_AMBIENT_HEAT = 21  # out to ambient
A_HEATER_CORE_HEAT = 22  # out to the cabin heater core
# the locked IVT's torque solve (appended): where its next evaluation starts
A_IVT_LOAD = 23  # |T_c| / T_max(R) of the last evaluation [-]
N_AUX = 24

# --- held inputs of the plant (actuator commands from the local controllers) ---
U_THROTTLE = 0  # [-] 0..1
U_FUEL_ON = 1  # 1 fuelled, 0 fuel cut / engine off
U_RATIO = 2  # [-]
U_CLUTCH = 3  # [-] 0..1
U_BRAKE_TORQUE = 4  # [N m]
U_ISA_TORQUE = 5  # [N m]
U_CLUTCH_LOCKED = 6  # 1 locked, 0 slipping (mode, set by the event logic)
U_SLIP_SIGN = 7  # sign of the slip torque held over one interval in slipping mode
U_GRADE = 8  # road grade [rad]
U_GRADE_SIN = 9  # sin and cos of the grade, once per interval for the road load
U_GRADE_COS = 10
# stepped gearbox (TCU commands and shift state); gears are numbered from 1
U_GEAR = 11  # engaged gear (the off-going one during a shift)
U_GEAR_NEXT = 12  # gear being shifted into
U_SHIFT_PHASE = 13  # 0 in gear, 1 torque phase, 2 inertia phase, 3 sync forced (timeout)
U_SHIFT_TORQUE = 14  # torque of the slipping shift clutch at the gearbox input [N m]
U_SHIFT_RATIO = 15  # ratio of the gear whose clutch slips in the inertia phase [-]
U_SHIFT_TIME = 16  # time since the shift began [s]
U_LOCKUP = 17  # converter lock-up clutch command 0..1 (DCT, AMT: the launch clutch's)
# gearbox variants (appended): the AMT's clutch re-engagement after a shift
U_AMT_REENGAGE = 18  # share of the clutch re-engagement still to go, 1 -> 0 (0: none)
# power-split (appended)
U_MG1_TORQUE = 19  # MG1 torque command [N m]
# P2 hybrid (appended); K0 locked or slipping is U_CLUTCH_LOCKED (the P2's clutch is K0)
U_K0 = 20  # K0 engagement command 0..1
U_K0_SIGN = 21  # sign of the K0 slip torque held over one interval while it slips
# series hybrid (appended)
U_GEN_TORQUE = 22  # generator torque command [N m]
# ambient (appended): the air around the car, held over an interval (set at each communication
# point from the run's ambient, constant or from the cycle file)
U_AMBIENT_TEMP_K = 23  # ambient air temperature [K]
U_AMBIENT_PRESSURE_PA = 24  # ambient pressure [Pa]
# engine thermal (appended)
U_CATALYST_HEATING = 25  # 1 while the ECU heats the catalyst after a cold start (spark retard)
# ambient effects (appended): set with the ambient, once per interval (core.ambient.set_ambient)
U_AIR_DENSITY_RATIO = 26  # air density over the vehicle files' reference density [-]
U_FULL_LOAD_FACTOR = 27  # engine full-load torque over the map's, ISO 1585 / SAE J1349 [-]
U_CLIMATE_MECH_W = 28  # climate-control power on the engine belt (AC compressor, blower) [W]
U_CLIMATE_ELEC_W = 29  # climate-control power on the traction battery [W]
N_INPUTS = 30

# --- scalar parameters, packed into one float64 array ---
P_INPUT_INERTIA = 0  # engine + flywheel + ISA + IVT input [kg m2]
P_EQUIVALENT_MASS = 1  # vehicle mass + wheels + IVT output reflected [kg]
P_MASS = 2  # test mass [kg]
P_WHEEL_RADIUS = 3  # [m]
P_FINAL_DRIVE_RATIO = 4
P_FINAL_DRIVE_EFFICIENCY = 5
P_CRR = 6
P_DRAG_AREA = 7  # 0.5 * rho * Cd * A [kg/m]
P_GRAVITY = 8
P_ACCESSORY_MECH_POWER = 9  # [W] on the engine shaft
P_ACCESSORY_ELEC_POWER = 10  # [W] on the battery
P_TAU_THROTTLE = 11
P_TAU_RATIO = 12
P_TAU_CLUTCH = 13
P_TAU_BRAKE = 14
P_TAU_ISA = 15
P_TAU_BATTERY = 16
P_CLUTCH_CAPACITY = 17  # [N m] at the IVT output
P_FUEL_LHV = 18  # [J/kg]
P_BATTERY_CAPACITY = 19  # [C]
P_COULOMBIC_EFFICIENCY = 20
P_SPEED_REG_ENGINE = 21  # below this input speed the motoring friction fades to zero [rad/s]
P_SPEED_REG_VEHICLE = 22  # below this speed rolling resistance and brakes fade to zero [m/s]
# uniform-grid descriptors: first point and inverse spacing
P_ENG_W0 = 23
P_ENG_INV_DW = 24
P_ENG_T0 = 25
P_ENG_INV_DT = 26
P_IVT_R0 = 27
P_IVT_INV_DR = 28
P_IVT_TN0 = 29
P_IVT_INV_DTN = 30
P_ISA_W0 = 31
P_ISA_INV_DW = 32
P_ISA_T0 = 33
P_ISA_INV_DT = 34
P_SOC0 = 35
P_INV_DSOC = 36
P_RATIO_MAX = 37
P_RATIO_MIN = 38
P_IDLE_SPEED = 39  # [rad/s]
P_ISA_MAX_TORQUE = 40
P_SOC_MIN = 41
P_SOC_MAX = 42
P_SOC_TARGET = 43
P_BRAKE_MAX_TORQUE = 44  # [N m] at the wheels, all four
# driver (Table 6); speed error in km/h
P_DRV_KP_ACC = 45
P_DRV_KI_ACC = 46
P_DRV_KD_ACC = 47
P_DRV_KP_BRK = 48
P_DRV_KI_BRK = 49
P_DRV_KD_BRK = 50
P_DRV_DERIV_TAU = 51  # derivative filter [s]
P_DRV_HOLD_BRAKE = 52  # pedal held at standstill [-]
# supervisory and local controllers
P_FUEL_CUT_SPEED = 53  # fuel cut allowed above this input speed [rad/s]
P_FUEL_RESUME_SPEED = 54  # fuel back on below this input speed [rad/s]
P_FUEL_CUT_VEHICLE_SPEED = 55  # no fuel cut below this vehicle speed [m/s]
P_IDLE_KP = 56  # idle-speed control [N m per rad/s]
P_IDLE_KI = 57  # [N m per rad]
P_GOVERNOR_GAIN = 58  # engine-speed governor on the torque request [N m per rad/s]
P_V_GRID0 = 59  # vehicle-speed grid of the supervisory tables [m/s]
P_V_INV_DV = 60
P_PW_GRID0 = 61  # wheel-power grid of the supervisory tables [W]
P_PW_INV_DPW = 62
P_CYCLE_T0 = 63  # drive cycle on a uniform grid
P_CYCLE_INV_DT = 64
P_TRACE_TOLERANCE = 65  # speed error counted as a trace miss [m/s]
P_DT_COMM = 66  # communication interval [s]
P_ECMS_S0 = 67  # equivalence factor
P_ECMS_KP = 68  # adaptation of s with SOC error
P_IDLE_STOP = 69  # 1 allows idle stop
P_ENGINE_START_SPEED = 70  # fuel comes on above this speed when cranking [rad/s]
P_RULE_CHARGE_GAIN = 71  # rule-based: charge torque per SOC error [N m]
P_RULE_ASSIST_FRACTION = 72  # rule-based: assist above this fraction of full load
P_REGEN_MIN_SPEED = 73  # no regeneration below this vehicle speed [m/s]
P_ENGINE_OFF_SPEED = 74  # idle stop below this vehicle speed [m/s]
P_SOLVER = 75  # 0 adaptive Heun-Euler, 1 fixed RK4, 2 fixed Heun (fast fidelity)
P_RTOL = 76
P_MAX_SUBSTEPS = 77
P_BATT_VMIN = 78
P_BATT_VMAX = 79
P_BATT_IMAX_DIS = 80
P_BATT_IMAX_CHG = 81
P_TARGET_RATE_UP = 82  # engine-speed target rate limits [rad/s2]
P_TARGET_RATE_DOWN = 83
P_POWER_FILTER_TAU = 84  # [s] filter on the wheel power that sets the engine speed
# ECMS tables: grids of wheel power, vehicle speed and equivalence factor
P_ECMS_P0 = 85
P_ECMS_INV_DP = 86
P_ECMS_V0 = 87
P_ECMS_INV_DV = 88
P_ECMS_SG0 = 89
P_ECMS_INV_DS = 90
P_ECMS_NP = 91
P_ECMS_S_MIN = 92
P_ECMS_S_MAX = 93
P_SOC_LOW = 94  # below this SOC the engine does not stop (hybrid) [-]
# reciprocals the plant multiplies by (a division costs several multiplications in the hot loop)
P_INV_TAU_THROTTLE = 95
P_INV_TAU_RATIO = 96
P_INV_TAU_CLUTCH = 97
P_INV_TAU_BRAKE = 98
P_INV_TAU_ISA = 99
P_INV_TAU_BATTERY = 100
P_INV_INPUT_INERTIA = 101
P_INV_EQUIVALENT_MASS = 102
P_INV_WHEEL_RADIUS = 103
P_INV_BATTERY_CAPACITY = 104
P_INV_SPEED_REG_ENGINE = 105
P_INV_SPEED_REG_VEHICLE = 106
P_DRV_COAST_BAND = 107  # accelerator-loop output between -band and 0 coasts, no pedal [-]
P_DRV_BRAKE_RATE = 108  # fastest rise of the brake pedal [1/s]
# look-ahead driver (appended)
P_DRV_LOOK_AHEAD = 109  # preview time of the driver's feed-forward, 0 = off [s]
P_DRV_REFERENCE_LEAD = 110  # the PID's reference leads an accelerating trace by this, 0 = off [s]
# coast-down road load (appended)
P_ROAD_LOAD_LINEAR = 111  # coast-down B [N/(m/s)], 0 for a body given as C_rr, C_d and A
# ambient and thermal (appended)
P_AMBIENT_TEMP_K = 112  # the run's ambient temperature at its start [K]
P_AMBIENT_PRESSURE_PA = 113  # the run's ambient pressure at its start [Pa]
P_INITIAL_TEMP_K = 114  # temperature the soaked components start at; 0 = warm (hot start) [K]
P_CABIN_SETPOINT_K = 115  # cabin temperature the climate control holds [K]
P_CABIN_CONDUCTANCE_W_K = 116  # cabin loss to ambient per kelvin [W/K]; 0 = no climate control
# engine thermal (appended): every architecture with an engine (components.engine_thermal)
P_ENG_WARM_TEMP_K = 117  # the engine is the warm map's at or above it; 0 = always warm [K]
P_ENG_INV_HEAT_CAPACITY = 118  # 1 / heat capacity of block, coolant and oil [K/J]; 0 = no engine
P_ENG_COOLANT_SHARE = 119  # share of the fuel power the gases give to the walls (coolant) [-]
P_ENG_INV_THERMOSTAT_BAND = 120  # 1 / rise from thermostat opening to fully open [1/K]
P_ENG_THERMOSTAT_OPEN_K = 121  # thermostat opening temperature [K]
P_ENG_RADIATOR_CONDUCTANCE_W_K = 122  # radiator, thermostat fully open [W/K]
P_ENG_AMBIENT_CONDUCTANCE_W_K = 123  # natural loss of the engine to ambient [W/K]
P_ENG_HEATER_CONDUCTANCE_W_K = 124  # heater core, coolant to cabin air at the set point [W/K]
P_ENG_FRICTION_T0_K = 125  # grid of T_ENGINE_COLD_FRICTION: first temperature [K]
P_ENG_FRICTION_INV_DT = 126  # and inverse spacing [1/K]
P_ENG_ENRICHMENT_PER_K = 127  # cold enrichment: extra fuel share per kelvin below warm [1/K]
P_ENG_CATALYST_FUEL_SHARE = 128  # extra fuel share while the catalyst is heated [-]
P_ENG_CATALYST_HEATING_S = 129  # fuelled time of catalyst heating after a cold start, 0 = none [s]
P_ENG_IDLE_STOP_MIN_TEMP_K = 130  # a hybrid's engine stops only once it has reached this [K]
# ambient effects, battery thermal and cabin climate (appended)
P_AIR_DENSITY_RATIO = 131  # air density at the start ambient over the reference density [-]
P_FULL_LOAD_FACTOR = 132  # full-load torque factor at the start ambient [-]
P_FULL_LOAD_PRESSURE_EXP = 133  # exponent of p / p_ref in the full-load factor [-]
P_FULL_LOAD_TEMP_EXP = 134  # exponent of T_ref / T in the full-load factor [-]
P_AMBIENT_VARIES = 135  # 1: the cycle gives a varying ambient on time, 2: on distance; else 0
P_BATT_THERMAL = 136  # 1 integrates the cell temperature (a start temperature was given)
P_BATT_REF_TEMP_K = 137  # temperature the battery's tables hold at (resistance factor 1) [K]
P_BATT_INV_HEAT_CAPACITY = 138  # 1 / (pack mass x specific heat) [K/J]
P_BATT_CONDUCTANCE_W_K = 139  # cell-to-cooling-air conductance, cooling fan on [W/K]
P_BATT_CONDUCTANCE_OFF_W_K = 140  # the same with the fan off (natural convection) [W/K]
P_BATT_FAN_ON_K = 141  # the cooling fan runs above this cell temperature [K]
P_BATT_RT0 = 142  # temperature grid of T_BATTERY_R_TEMP: first point [K] and inverse spacing
P_BATT_INV_DRT = 143
P_CABIN_SOLAR_W = 144  # solar heat through the glazing into the cabin [W]
P_CABIN_COOLING_COP = 145  # AC coefficient of performance, heat removed / compressor power [-]
P_CABIN_HEATING_COP = 146  # electric heater's heat / electric power, 0 = heat from the coolant [-]
P_CABIN_BLOWER_W = 147  # blower power while the climate control is on [W]
P_CABIN_ELECTRIC = 148  # 1 when the climate loads draw on the battery, 0 on the engine belt
P_BATT_COLD_K = 149  # below this cell temperature a hybrid keeps its engine running [K]
# the grid of a varying ambient's tables: first point and inverse spacing, on time [s] (the
# cycle's grid) or on the distance driven [m] (P_AMBIENT_VARIES = 2)
P_AMBIENT_X0 = 150
P_AMBIENT_INV_DX = 151
P_FUEL_CUT_DELAY = 152  # overrun lasts this long before the fuel is cut [s]
# slots an architecture defines for itself (its own module names them, P_ARCH + i)
P_ARCH = 153
N_ARCH_PARAMS = 32  # raised from 16 for the DCT and AMT, the power-split and the P2 hybrid
# the lookup tables live in one flat array; for table M its offset and shape sit at
# P_TABLES + 3 * M + (0, 1, 2)
P_TABLES = P_ARCH + N_ARCH_PARAMS
T_ENGINE_FUEL = 0  # [speed, torque] fuel rate [kg/s]
T_ENGINE_FULL_LOAD = 1  # [speed] [N m]
T_ENGINE_MOTORING = 2  # [speed] [N m], negative
T_IVT_LOSS = 3  # [ratio, |normalised output torque|] [N m]
T_IVT_MAX_OUTPUT = 4  # [ratio] [N m]
T_ISA_LOSS = 5  # [speed, torque] [W]
T_ISA_MAX_MOTOR = 6  # [speed] [N m]
T_ISA_MAX_GEN = 7  # [speed] [N m], positive magnitude
T_BATTERY_OCV = 8  # [soc] [V]
T_BATTERY_R_DIS = 9  # [soc] [ohm]
T_BATTERY_R_CHG = 10  # [soc] [ohm]
T_MAX_WHEEL_TORQUE = 11  # [vehicle speed] [N m]
T_OPTIMAL_SPEED = 12  # [wheel power, vehicle speed] [rad/s]
T_CYCLE_SPEED = 13  # [time] [m/s]
T_CYCLE_GRADE = 14  # [time] [rad]
T_ECMS_SPEED = 15  # [s x wheel power, vehicle speed] engine speed [rad/s]
T_ECMS_ISA = 16  # [s x wheel power, vehicle speed] ISA torque [N m]
T_ECMS_FUEL_CUT = 17  # [s x wheel power, vehicle speed] 1 = ISA drives, engine dragged
T_GEAR_RATIO = 18  # [gear - 1] input:output speed ratio of a stepped gearbox
T_GEAR_EFFICIENCY = 19  # [gear - 1] load efficiency of each gear
T_TC_TORQUE_RATIO = 20  # [speed ratio 0..1] torque-converter torque ratio T_t / T_p
T_TC_CAPACITY = 21  # [speed ratio 0..1] impeller torque per impeller speed squared [N m s2]
T_UPSHIFT_SPEED = 22  # [gear - 1, pedal 0..1] upshift from this gear above this speed [m/s]
T_DOWNSHIFT_SPEED = 23  # [gear - 2, pedal 0..1] downshift from gear + 1 below this speed [m/s]
# power-split (appended)
T_MG1_LOSS = 24  # [speed, torque] MG1 loss [W]
T_MG1_MAX_MOTOR = 25  # [speed] [N m]
T_MG1_MAX_GEN = 26  # [speed] [N m], positive magnitude
T_SPLIT_ENGINE_POWER = 27  # [s x wheel power, vehicle speed] ECMS engine power, 0 = off [W]
T_SPLIT_LINE_SPEED = 28  # [engine power] best-efficiency engine speed [rad/s]
T_SPLIT_ENGINE_SPEED = 29  # [s x wheel power, vehicle speed] ECMS engine speed [rad/s]
# series hybrid (appended)
T_GEN_LOSS = 30  # [speed, torque] generator and inverter loss [W]
T_GEN_MAX_MOTOR = 31  # [speed] generator envelope, motoring (cranking) [N m]
T_GEN_MAX_GEN = 32  # [speed] generator envelope, generating, positive magnitude [N m]
T_GENSET_SPEED = 33  # [genset electrical power] best-efficiency line: speed [rad/s]
T_GENSET_TORQUE = 34  # [genset electrical power] best-efficiency line: engine torque [N m]
T_GENSET_FUEL = 35  # [genset electrical power] best-efficiency line: fuel rate [kg/s]
# engine thermal (appended)
T_ENGINE_COLD_FRICTION = 36  # [temperature] extra friction share (nu/nu_warm)^n - 1 [-]
# ambient and battery thermal (appended)
T_CYCLE_AMBIENT_TEMP = 37  # [time or distance] ambient temperature from the cycle file [K]
T_CYCLE_AMBIENT_PRESSURE = 38  # [time or distance] ambient pressure from the cycle file [Pa]
T_BATTERY_R_TEMP = 39  # [cell temperature] resistance over its value at the reference [-]
N_TABLES = 40
N_PARAMS = P_TABLES + 3 * N_TABLES

# --- supervisory-controller state (8 ms) and local-controller state (1 kHz) ---
# held requests from the SCU to the local controllers
R_ENGINE_TORQUE = 0  # [N m]
R_RATIO = 1
R_CLUTCH = 2
R_BRAKE_TORQUE = 3
R_ISA_TORQUE = 4
R_FUEL_ON = 5
R_ENGINE_ON = 6  # engine wanted running (HEV idle stop)
R_TARGET_SPEED = 7  # engine speed target [rad/s]
R_WHEEL_POWER = 8  # demanded wheel power [W]
R_MODE = 9  # operating mode code (see MODE_*)
# stepped automatic: the SCU's gear and lock-up choice, and what the TCU reads over the bus
R_GEAR = 10  # gear wanted
R_LOCKUP = 11  # lock-up clutch wanted 0..1
R_TURBINE_TORQUE = 12  # estimated torque into the gearbox [N m]
R_OUTPUT_SPEED = 13  # gearbox output speed [rad/s]
# gearbox variants (appended): the speeds the TCU's launch-clutch control reads over the bus
R_ENGINE_SPEED = 14  # measured engine speed [rad/s]
R_INPUT_SPEED = 15  # measured gearbox input-shaft speed [rad/s]
# power-split (appended)
R_RING_TORQUE = 16  # torque wanted at the ring from MG1's reaction and MG2 together [N m]
# P2 hybrid (appended)
R_K0 = 17  # disconnect clutch K0 engagement wanted 0..1
N_REQUESTS = 18

MODE_STANDSTILL = 0
MODE_TRACTION = 1
MODE_OVERRUN = 2  # fuel cut, engine dragged
MODE_IDLE = 3
MODE_ENGINE_OFF = 4
MODE_CRANKING = 5
MODE_REGEN = 6
MODE_ASSIST = 7
MODE_CHARGE = 8
# P2 hybrid (appended)
MODE_ELECTRIC = 9  # electric drive: K0 open, engine off

# controller memory (integrators, filters, flags), one float64 array
C_DRV_I_ACC = 0
C_DRV_I_BRK = 1
C_DRV_E_FILT = 2  # filtered error derivative [km/h/s]
C_DRV_E_PREV = 3
C_ACC_PEDAL = 4
C_BRK_PEDAL = 5
C_IDLE_I = 6
C_FUEL_ON = 7  # ECU latch
C_ECMS_S = 8
C_ENGINE_RUNNING = 9
C_CRANK_TIME = 10
C_TARGET_SPEED = 11  # rate-limited engine speed target [rad/s]
C_POWER_FILT = 12  # filtered wheel-power demand for the operating line [W]
C_ENGINE_TIMER = 13  # time since the engine last started or stopped [s]
C_OVERRUN_TIMER = 14  # time with the accelerator released [s]
C_MCU_AGE = 15  # time since the MCU last evaluated the battery and loss limits [s]
C_MCU_SHAFT_MOTOR = 16  # shaft power at the motoring limit, held between evaluations [W]
C_MCU_SHAFT_GEN = 17  # shaft power at the generating limit, held [W]
C_DRV_FOOT = 18  # where the driver's foot is: FOOT_* of controllers.driver_kernels
C_DRV_SWITCHES = 19  # times the foot moved from the accelerator to the brake
# speed (appended): the machine's torque window a supervisor evaluated at its tick, kept for
# the MCU at the same tick (same speed and SOC, so the same window: evaluated once, not twice)
C_WINDOW_VALID = 20  # 1 once a supervisor has stored a window
C_WINDOW_SPEED = 21  # shaft speed it was evaluated at [rad/s], >= 0
C_WINDOW_SOC = 22  # SOC it was evaluated at [-]
C_WINDOW_T_MIN = 23  # [N m]
C_WINDOW_T_MAX = 24  # [N m]
# engine thermal (appended)
C_ENGINE_FUELLED_TIME = 25  # time the engine has been fuelled since the start, while counted [s]
C_ENGINE_WARMED = 26  # 1 once the engine has reached its idle-stop temperature (latched)
# controller memory an architecture defines for itself (C_ARCH + i)
C_ARCH = 27
N_ARCH_CONTROLLER_STATES = 8
N_CONTROLLER_STATES = C_ARCH + N_ARCH_CONTROLLER_STATES

# --- status counters returned by the kernel ---
S_TRACE_MISS_STEPS = 0  # communication steps with |error| above the tolerance
S_TRACE_MISS_FIRST_T = 1  # first time of a miss [s], -1 when none
S_WORST_ERROR = 2  # largest |v_ref - v| [m/s]
S_WORST_ERROR_T = 3
S_SUM_SQ_ERROR = 4  # sum of squared error * dt [m2/s]
S_SOLVER_REJECTIONS = 5
S_SOLVER_STEPS = 6
S_CLUTCH_LOCKS = 7
S_CLUTCH_UNLOCKS = 8
S_ENGINE_STARTS = 9
S_ENGINE_STOPS = 10
S_ISA_LIMITED = 11  # steps where the ISA request was limited by envelope or battery
S_SOC_MIN = 12
S_SOC_MAX = 13
S_MIN_STEP = 14  # smallest solver step taken [s]
S_NAN = 15  # 1 if a state went non-finite; the run stops
S_NAN_T = 16
S_VEHICLE_CLAMPS = 17
S_SUBSTEP_LIMIT = 18  # intervals where the solver hit its substep limit
S_MAX_SLIP = 19
S_FUEL_CUT_STEPS = 20
S_GEAR_SHIFTS = 21  # completed gear shifts
# power-split (appended)
S_MG1_LIMITED = 22  # 1 kHz steps where MG1's speed-control torque hit its envelope
# series hybrid (appended)
S_GENSET_SHORT_RUNS = 23  # genset stops before its minimum on time (forced by the SOC ceiling)
S_GENSET_FORCED_STARTS = 24  # genset starts before its minimum off time (the bus needed it)
N_STATUS = 25

# --- log channels ---
L_TIME = 0
L_REF_SPEED = 1
L_VEHICLE_SPEED = 2
L_ENGINE_SPEED = 3
L_ENGINE_TORQUE = 4
L_FUEL_RATE = 5
L_FUEL_MASS = 6
L_RATIO = 7
L_RATIO_CMD = 8
L_CLUTCH = 9
L_CLUTCH_LOCKED = 10
L_BRAKE_TORQUE = 11
L_ACC_PEDAL = 12
L_BRK_PEDAL = 13
L_ISA_TORQUE = 14
L_ISA_POWER_ELEC = 15
L_BATT_POWER = 16
L_BATT_CURRENT = 17
L_BATT_VOLTAGE = 18
L_SOC = 19
L_IVT_LOSS_TORQUE = 20
L_OUTPUT_TORQUE = 21
L_WHEEL_POWER_DEMAND = 22
L_TARGET_SPEED = 23
L_FUEL_ON = 24
L_MODE = 25
L_DISTANCE = 26
L_THROTTLE = 27
L_GEAR = 28
L_TURBINE_SPEED = 29
L_LOCKUP = 30
# power-split (appended)
L_MG1_SPEED = 31
L_MG1_TORQUE = 32
L_MG2_SPEED = 33
# P2 hybrid (appended)
L_ENGINE_SHAFT_SPEED = 34
L_K0 = 35
# series hybrid (appended)
L_GEN_TORQUE = 36
L_GEN_POWER_ELEC = 37
# engine thermal (appended)
L_ENGINE_TEMP_C = 38
L_ENGINE_HEAT = 39
L_RADIATOR_HEAT = 40
L_ENGINE_AMBIENT_HEAT = 41
L_HEATER_CORE_HEAT = 42
# battery thermal and cabin climate (appended)
L_BATTERY_TEMP_C = 43
L_CLIMATE_POWER = 44
L_AMBIENT_TEMP_C = 45
N_LOG = 46

LOG_CHANNELS = (
    ("time_s", "s", "simulation time"),
    ("reference_speed_m_s", "m/s", "drive-cycle speed"),
    ("vehicle_speed_m_s", "m/s", "vehicle speed"),
    ("engine_speed_rad_s", "rad/s", "input shaft (engine) speed"),
    ("engine_torque_n_m", "N m", "engine brake torque (negative when dragged with fuel cut)"),
    ("fuel_rate_kg_s", "kg/s", "fuel mass flow"),
    ("fuel_mass_kg", "kg", "fuel burnt since the start"),
    ("ratio", "-", "IVT ratio R_TX = w_out / w_in"),
    ("ratio_command", "-", "IVT ratio command from the TCU"),
    ("clutch_engagement", "-", "clutch engagement 0..1"),
    ("clutch_locked", "-", "1 when the clutch is locked"),
    ("brake_torque_n_m", "N m", "friction brake torque at the wheels"),
    ("accelerator_pedal", "-", "driver accelerator pedal 0..1"),
    ("brake_pedal", "-", "driver brake pedal 0..1"),
    (
        "isa_torque_n_m",
        "N m",
        "electric machine torque: ISA, or BEV traction (negative generating)",
    ),
    ("isa_electrical_power_w", "W", "electric machine electrical power (negative charging)"),
    ("battery_power_w", "W", "battery terminal power (negative charging)"),
    ("battery_current_a", "A", "battery current (negative charging)"),
    ("battery_voltage_v", "V", "battery terminal voltage"),
    ("soc", "-", "battery state of charge"),
    ("ivt_loss_torque_n_m", "N m", "IVT loss torque at the input"),
    ("ivt_output_torque_n_m", "N m", "torque at the IVT output (clutch)"),
    ("wheel_power_demand_w", "W", "wheel power demanded by the driver"),
    ("engine_speed_target_rad_s", "rad/s", "engine speed target of the supervisory controller"),
    ("fuel_on", "-", "1 when fuelled"),
    ("mode", "-", "supervisory operating mode code"),
    ("distance_m", "m", "distance driven"),
    ("throttle", "-", "engine torque fraction of full load"),
    ("gear", "-", "engaged gear of a stepped gearbox (the off-going one while shifting)"),
    ("turbine_speed_rad_s", "rad/s", "torque-converter turbine (gearbox input) speed"),
    ("lockup_engagement", "-", "converter lock-up clutch engagement 0..1"),
    # power-split (appended)
    ("mg1_speed_rad_s", "rad/s", "MG1 (sun) speed of a power-split"),
    ("mg1_torque_n_m", "N m", "MG1 torque on the sun (negative generating at positive speed)"),
    ("mg2_speed_rad_s", "rad/s", "MG2 speed of a power-split (its torque is isa_torque_n_m)"),
    # P2 hybrid (appended)
    (
        "engine_shaft_speed_rad_s",
        "rad/s",
        "engine crankshaft speed (P2: apart from the motor shaft)",
    ),
    ("k0_engagement", "-", "disconnect clutch K0 engagement 0..1"),
    # series hybrid (appended)
    ("generator_torque_n_m", "N m", "generator torque on the genset shaft (negative generating)"),
    ("generator_electrical_power_w", "W", "generator electrical power (negative delivering)"),
    # engine thermal (appended)
    ("engine_temperature_c", "°C", "engine block, coolant and oil temperature (one lumped node)"),
    ("engine_heat_w", "W", "heat into the engine block (from the gases, and the friction)"),
    ("radiator_heat_w", "W", "heat the radiator rejects through the thermostat"),
    ("engine_ambient_heat_w", "W", "heat the engine loses to ambient (natural convection)"),
    ("heater_core_heat_w", "W", "heat the cabin heater core draws from the coolant"),
    # battery thermal and cabin climate (appended)
    ("battery_temperature_c", "°C", "lumped cell temperature of the traction battery"),
    ("climate_power_w", "W", "climate-control power: AC compressor, electric heater, blower"),
    ("ambient_temperature_c", "°C", "ambient air temperature"),
)
assert len(LOG_CHANNELS) == N_LOG

MODE_NAMES = {
    MODE_STANDSTILL: "standstill",
    MODE_TRACTION: "traction",
    MODE_OVERRUN: "overrun (fuel cut)",
    MODE_IDLE: "idle",
    MODE_ENGINE_OFF: "engine off",
    MODE_CRANKING: "cranking",
    MODE_REGEN: "regenerative braking",
    MODE_ASSIST: "ISA assist",
    MODE_CHARGE: "charging",
    MODE_ELECTRIC: "electric drive (K0 open)",
}
