"""Reference sources: end-effector pose references (pose) and the IK that turns them into
joint references (ik/).
"""
