"""The Panda model: plant loading, limits, link segments (robot.py) and the compiled
serial-chain kinematics and dynamics everything else computes on (chain.py).
"""
