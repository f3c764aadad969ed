"""crackdamp: frictional energy dissipation in cracked elastic plates.

Python bindings over the crackdamp library (the same code the ``crackdamp`` command-line
tool runs). Keyword arguments are the CLI's options with ``-`` → ``_`` (``--max-cycles`` →
``max_cycles``; ``--lambda`` → ``lambda_``) and have the same defaults. Stresses are
3-tuples ``(sxx, sxy, syy)`` (or :class:`Stress`). Invalid input raises
:class:`CrackdampError` (a ``ValueError``) with the CLI's message; a result the solver
cannot guarantee is returned with its ``status``.

Example::

    import crackdamp as cd
    cracks = cd.generate(n=10, mean_a=0.1)
    r = cd.cycle(cracks, friction=0.6, s0=(-1, 0, -1), s1=(0, 1, 0), lambda_=1.5)
    print(r.status, r.W_star, r.beta)
"""

from typing import NamedTuple

from ._crackdamp import (
    DEFAULT_MODE_TOL,
    DEFAULT_SEED,
    CrackdampError,
    CrackSet,
    CycleResult,
    LoadCase,
    Material,
    Result,
    System,
    __version__,
    cycle,
    elastic,
    generate,
    shakedown,
    stiffness,
    study,
    uncoupled,
)


class Stress(NamedTuple):
    """A plane stress ``(sxx, sxy, syy)``, tension positive; any 3-tuple works too."""

    sxx: float
    sxy: float
    syy: float


__all__ = [
    "DEFAULT_MODE_TOL",
    "DEFAULT_SEED",
    "CrackdampError",
    "CrackSet",
    "CycleResult",
    "LoadCase",
    "Material",
    "Result",
    "Stress",
    "System",
    "__version__",
    "cycle",
    "elastic",
    "generate",
    "shakedown",
    "stiffness",
    "study",
    "uncoupled",
]
