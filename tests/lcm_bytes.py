"""Robot-side bytes for the LCM tests: a status as drake-franka-driver would send it."""

from drake import lcmt_panda_status


def status_bytes(utime, q, v, num_joints=7):
    msg = lcmt_panda_status()
    msg.utime, msg.num_joints = int(utime), num_joints
    for name in ("joint_position_desired", "joint_velocity_desired", "joint_acceleration_desired",
                 "joint_torque", "joint_torque_desired", "joint_torque_external"):
        setattr(msg, name, [0.0] * num_joints)
    msg.joint_position, msg.joint_velocity = list(q), list(v)
    return msg.encode()
