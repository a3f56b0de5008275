"""Compiler flags shared by the kernels.

Fast-math without ``nnan``/``ninf``: reassociation, contraction into FMAs and reciprocals are
allowed (≈ 20 % faster force loop), NaN and infinity keep their meaning so that a blown-up run is
still detected.  Results are deterministic for a given build.
"""

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
