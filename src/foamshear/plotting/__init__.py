"""Plotting: the only part of foamshear that imports matplotlib.

Every function takes the data it draws and an optional ``ax`` and returns the Axes.
"""
