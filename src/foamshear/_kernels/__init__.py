"""Numba kernels (``@njit(cache=True)``, the threaded ones ``parallel=True``): the lowest layer,
importing numba and numpy only.

Kernels take a few NamedTuples of contiguous arrays and plain scalars (``structs``: ``State``,
``PairList``, ``Params``, ...), never validate user input and never raise on it: the layers
above (``foamshear.model``, ``foamshear.engine``) do that first.  Arrays of bubble indices (the
pair list, the wall bubbles) are ``uint32``: numba gives a signed index a negative-index
wraparound test at every use, an unsigned one none.

Importing this package first points numba's on-disk cache at a directory named by the kernels'
sources (`foamshear._kernels._cache`), before any kernel is decorated.
"""

from foamshear._kernels import _cache  # noqa: F401  (must run before any @njit below)
