"""flexdamp: active vibration control of flexible structures.

Data flows one way, each package importing only those before it (checked by the
import-linter contract in ``pyproject.toml``; see ``ARCHITECTURE.md``):

:mod:`structure` -> :mod:`actuators` -> :mod:`plant` -> :mod:`metrics` -> :mod:`control` ->
:mod:`simulate` -> :mod:`scenario` -> :mod:`study` -> :mod:`explore` -> ``cli``.
"""

__version__ = "0.1.0"
