"""The pre-stabilizing control layer: PD+gravity (seed 000 eq. 9).
"""
