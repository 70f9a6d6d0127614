"""flexdamp: active vibration control of flexible structures.

Data flows one way: :mod:`structure` -> :mod:`actuators` -> :mod:`plant` ->
:mod:`control` -> :mod:`simulate` -> :mod:`metrics` -> :mod:`study` -> ``cli``.
"""

__version__ = "0.1.0"
