"""Judging runs after the fact, independently of the controller: constraint metrics of a
run log (metrics), the promises each controller makes (checks, `erg-drake check`), the
Lyapunov and energy checks with Drake's tools (lyapunov) and the figures (plots).
"""
