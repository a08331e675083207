"""orientkit_native: batch orientation mathematics on numpy arrays (orientkit's native core).

The functions live in the compiled module `orientkit_native._core`; this package re-exports them,
so `import orientkit_native` gives the whole API (type stubs: `__init__.pyi` beside this file).

Quaternions are [w, x, y, z]; angles are radians; column vectors, v' = R v; quat_multiply(b, a)
applies a first. Leading dimensions broadcast; bad input raises InputError (a ValueError) naming
the function, the argument and the first offending index, also as its attributes.
"""

from ._core import *  # noqa: F403  (every public name of the compiled module)
from ._core import __version__ as __version__
