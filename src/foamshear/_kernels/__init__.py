"""Numba kernels (``@njit(cache=True)`` only).

Kernels take contiguous float64 / int32 arrays and plain scalars, never validate user input and
never raise on it: the Python layer (``packing``, ``simulation``) does that first.
"""
