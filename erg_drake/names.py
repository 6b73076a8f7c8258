"""Names of a scenario diagram's subsystems, exported ports and loggers.

Tools find systems by these names (the run log, `erg-drake check`, tests). Every logger the
run diagram adds is one of LOGGERS, and the run log drains exactly these: a logger cannot be
added under another name (erg_drake.runlog.add_logger refuses it) and so cannot drop out of
the log.

A scenario diagram (erg_drake.run.diagram) holds the STATION and CONTROLLER subdiagrams,
the reference source(s) and the loggers; `find_system` looks inside the subdiagrams.
"""

# The parts of a scenario diagram.
STATION = "station"
CONTROLLER = "controller"
REFERENCES = "references"

# Inside the station.
PLANT = "plant"
OBSTACLES = "obstacles"
VISUALIZER = "meshcat_visualizer"
VELOCITY_INTERFACE = "joint_velocity_interface"
# Inside the controller subdiagrams.
PD_GRAVITY = "pd_gravity"
GOVERNOR = "erg"
BRAKING = "braking_qp"
SEPARATION = "separation_sensor"
# An observer beside a faulty sensor (the braking QP's true separation, logged only).
TRUE_SEPARATION = "true_separation_sensor"
# The LCM seam (erg_drake.lcm_io): the robot side, the controller side, the people.
FRANKA_ARM = "franka_arm"
COMMAND_INBOX = "command_inbox"
STATUS_OUTBOX = "status_outbox"
STATUS_INBOX = "status_inbox"
OBSTACLE_INBOX = "obstacle_inbox"
GRAVITY_REMOVED = "gravity_removed"
COMMAND_OUTBOX = "command_outbox"
OBSTACLE_OUTBOX = "obstacle_outbox"
LCM_ROBOT = "lcm_robot"
LCM_STATION = "lcm_station"

LOG_STATE = "log_state"
LOG_ACTUATION = "log_actuation"
LOG_Q_APPLIED = "log_q_applied"
LOG_OBSTACLES = "log_obstacles"
LOG_OBSTACLE_AGE = "log_obstacle_age"
LOG_ERG_Q_APPLIED = "log_erg_q_applied"
LOG_ERG_Q_TARGET = "log_erg_q_target"
LOG_ERG_DIAGNOSTICS = "log_erg_diagnostics"
LOG_ERG_COMPUTE_TIME = "log_erg_compute_time"
LOG_BRAKING_COMMAND = "log_braking_command"
LOG_BRAKING_DIAGNOSTICS = "log_braking_diagnostics"
LOG_BRAKING_COMPUTE_TIME = "log_braking_compute_time"
LOG_SEPARATION = "log_separation"
LOG_TRUE_SEPARATION = "log_true_separation"
LOG_EE_TARGET = "log_ee_target"
LOG_IK_DIAGNOSTICS = "log_ik_diagnostics"
LOG_LCM_ROBOT = "log_lcm_robot"
LOG_LCM_COMMAND_COUNTS = "log_lcm_command_counts"
LOG_LCM_STATUS = "log_lcm_status"
LOG_LCM_OUTBOX = "log_lcm_outbox"
LOG_LCM_OBSTACLES = "log_lcm_obstacles"
LOG_LCM_COMMAND_AGE = "log_lcm_command_age"

LOGGERS = (
    LOG_STATE, LOG_ACTUATION, LOG_Q_APPLIED, LOG_OBSTACLES, LOG_OBSTACLE_AGE,
    LOG_ERG_Q_APPLIED, LOG_ERG_Q_TARGET, LOG_ERG_DIAGNOSTICS, LOG_ERG_COMPUTE_TIME,
    LOG_BRAKING_COMMAND, LOG_BRAKING_DIAGNOSTICS, LOG_BRAKING_COMPUTE_TIME, LOG_SEPARATION,
    LOG_TRUE_SEPARATION, LOG_EE_TARGET, LOG_IK_DIAGNOSTICS, LOG_LCM_ROBOT,
    LOG_LCM_COMMAND_COUNTS, LOG_LCM_STATUS, LOG_LCM_OUTBOX, LOG_LCM_OBSTACLES,
    LOG_LCM_COMMAND_AGE,
)
"""Every logger a scenario diagram can hold."""

# Exported ports. The station's (and the LCM station's) and a scenario diagram's:
STATE_PORT = "state"
TRUE_STATE_PORT = "true_state"
ACTUATION_PORT = "actuation"
VELOCITY_COMMAND_PORT = "velocity_command"
OBSTACLES_PORT = "obstacles"
TRUE_OBSTACLES_PORT = "true_obstacles"
OBSTACLES_VECTOR_PORT = "obstacles_vector"
OBSTACLE_AGE_PORT = "obstacle_age"
GHOST_Q_PORT = "ghost_q"
PERSON_MOTION_TIME_PORT = "person_motion_time"
PERSON_OFFSET_PORT = "person_offset"
# A controller subdiagram's (inputs STATE_PORT, Q_REFERENCE_PORT, OBSTACLES_PORT):
Q_REFERENCE_PORT = "q_reference"
Q_APPLIED_PORT = "q_applied"
DIAGNOSTICS_PORT = "diagnostics"
COMPUTE_TIME_PORT = "compute_time"
SEPARATION_PORT = "separation"
# A scenario diagram's diagnostics, by controller:
ERG_DIAGNOSTICS_PORT = "erg_diagnostics"
BRAKING_DIAGNOSTICS_PORT = "braking_diagnostics"
# The LCM seam's records:
STATUS_AGE_PORT = "status_age"
STATE_AGE_PORT = "state_age"
STATUS_TIME_PORT = "status_time"
COMMAND_SENT_PORT = "command_sent"
Q_IN_FORCE_PORT = "q_in_force"
STATE_TIME_PORT = "state_time"
STATUS_COUNTS_PORT = "status_counts"
OUTBOX_COUNTS_PORT = "outbox_counts"
OBSTACLE_COUNTS_PORT = "obstacle_counts"
ROBOT_DIAGNOSTICS_PORT = "robot_diagnostics"
COMMAND_COUNTS_PORT = "command_counts"
COMMAND_AGE_PORT = "command_age"


def find_system(diagram, name: str):
    """The subsystem `name` of `diagram` or of any subdiagram in it (depth first); KeyError
    if there is none."""
    if diagram.HasSubsystemNamed(name):
        return diagram.GetSubsystemByName(name)
    for system in diagram.GetSystems():
        if hasattr(system, "HasSubsystemNamed"):
            try:
                return find_system(system, name)
            except KeyError:
                pass
    raise KeyError(f"no subsystem named {name!r} in {diagram.get_name()!r}")
