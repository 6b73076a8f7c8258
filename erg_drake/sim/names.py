"""Names of a scenario diagram's subsystems, exported ports and loggers.

Tools find systems by these names (the run log, `erg-drake check`, tests). Every logger the
builder adds is one of LOGGERS, and the run log drains exactly these: a logger cannot be
added under another name (sim.diagram refuses it) and so cannot drop out of the log.
"""

PLANT = "plant"
CONTROLLER = "pd_gravity"
GOVERNOR = "erg"
BRAKING = "braking_qp"
VELOCITY_INTERFACE = "joint_velocity_interface"
REFERENCES = "references"
OBSTACLES = "obstacles"
SEPARATION = "separation_sensor"
TRUE_SEPARATION = "true_separation_sensor"
VISUALIZER = "meshcat_visualizer"
# The LCM seam (erg_drake.lcm_io): the robot side, the controller side, the people.
FRANKA_ARM = "franka_arm"
COMMAND_INBOX = "command_inbox"
STATUS_OUTBOX = "status_outbox"
STATUS_INBOX = "status_inbox"
OBSTACLE_INBOX = "obstacle_inbox"
GRAVITY_REMOVED = "gravity_removed"
COMMAND_OUTBOX = "command_outbox"
OBSTACLE_OUTBOX = "obstacle_outbox"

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

LOGGERS = (
    LOG_STATE, LOG_ACTUATION, LOG_Q_APPLIED, LOG_OBSTACLES, LOG_OBSTACLE_AGE,
    LOG_ERG_Q_APPLIED, LOG_ERG_Q_TARGET, LOG_ERG_DIAGNOSTICS, LOG_ERG_COMPUTE_TIME,
    LOG_BRAKING_COMMAND, LOG_BRAKING_DIAGNOSTICS, LOG_BRAKING_COMPUTE_TIME, LOG_SEPARATION,
    LOG_TRUE_SEPARATION, LOG_EE_TARGET, LOG_IK_DIAGNOSTICS, LOG_LCM_ROBOT,
    LOG_LCM_COMMAND_COUNTS, LOG_LCM_STATUS, LOG_LCM_OUTBOX, LOG_LCM_OBSTACLES,
)
"""Every logger a scenario diagram can hold."""

# Exported output ports of every scenario diagram (and of some controller types).
STATE_PORT = "state"
ACTUATION_PORT = "actuation"
Q_APPLIED_PORT = "q_applied"
Q_REFERENCE_PORT = "q_reference"
OBSTACLES_PORT = "obstacles"
ERG_DIAGNOSTICS_PORT = "erg_diagnostics"
BRAKING_DIAGNOSTICS_PORT = "braking_diagnostics"
VELOCITY_COMMAND_PORT = "velocity_command"
