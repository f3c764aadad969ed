"""Type stubs of the crackdamp package (the compiled module ``crackdamp._crackdamp``)."""

from os import PathLike
from typing import Any, Dict, List, Literal, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
DEFAULT_SEED: int
DEFAULT_MODE_TOL: float

ArrayLike = npt.ArrayLike
StressLike = Union["Stress", Tuple[float, float, float], Sequence[float]]
PathArg = Union[str, "PathLike[str]"]
CracksArg = Union["CrackSet", PathArg]
ModelArg = Literal["first-order", "galerkin"]
ModesArg = Union[int, Literal["auto"], str]

class CrackdampError(ValueError):
    """Invalid input: the message names the keyword argument, file, line or field."""

class Stress(NamedTuple):
    """A plane stress ``(sxx, sxy, syy)``, tension positive."""

    sxx: float
    sxy: float
    syy: float

class CrackSet:
    """Validated straight cracks: centre ``x, y``, semi-length ``a``, angle ``phi`` (rad)."""

    def __init__(self, x: ArrayLike, y: ArrayLike, a: ArrayLike, phi: ArrayLike) -> None: ...
    @staticmethod
    def from_csv(path: PathArg) -> "CrackSet":
        """Read a crack CSV (header ``x,y,a,phi``)."""
    @staticmethod
    def from_numpy(arr: ArrayLike) -> "CrackSet":
        """From an ``(N, 4)`` array of rows ``x, y, a, phi``."""
    def to_numpy(self) -> npt.NDArray[np.float64]:
        """``(N, 4)`` float64 array, columns ``x, y, a, phi``."""
    def to_csv(self, path: PathArg) -> None: ...
    def interaction_coefficient(self) -> float:
        """Interaction coefficient I (Eq. 42)."""
    def bounding_box(self) -> Tuple[float, float, float, float]: ...
    @property
    def mean_a(self) -> float:
        """Mean semi-length (Eq. 43)."""
    def __len__(self) -> int: ...

class Material:
    """Isotropic material: ``mu``, ``nu``, ``plane`` = "strain" or "stress"."""

    def __init__(self, mu: float = 1.0, nu: float = 0.25, plane: Literal["strain", "stress"] = "strain") -> None: ...
    @property
    def mu(self) -> float: ...
    @property
    def nu(self) -> float: ...
    @property
    def plane(self) -> str: ...
    @property
    def kappa(self) -> float: ...
    @property
    def k(self) -> float:
        """Self stiffness 16 mu / (pi (kappa + 1)) (Eq. 21)."""

class LoadCase:
    """Loading S0 + lambda S1 g(t) (Eq. 41) with friction coefficient and scale p0."""

    def __init__(self, friction: float, s0: StressLike, s1: StressLike, p0: float = 1.0) -> None: ...
    @property
    def friction(self) -> float: ...
    @property
    def s0(self) -> Tuple[float, float, float]: ...
    @property
    def s1(self) -> Tuple[float, float, float]: ...
    @property
    def p0(self) -> float: ...

class System:
    """A bare discrete system: SPD ``(2N, 2N)`` stiffness, friction, mean load, amplitude."""

    def __init__(
        self, stiffness: ArrayLike, friction: Union[float, ArrayLike], mean_load: ArrayLike, amplitude: ArrayLike
    ) -> None: ...
    @staticmethod
    def from_json(path: PathArg) -> "System": ...
    @staticmethod
    def from_cracks(
        cracks: CracksArg,
        *,
        friction: Optional[float] = None,
        s0: Optional[StressLike] = None,
        s1: Optional[StressLike] = None,
        p0: Optional[float] = None,
        case: Optional[LoadCase] = None,
        coupling: Literal["full", "none"] = "full",
        material: Optional[Material] = None,
        mu: Optional[float] = None,
        nu: Optional[float] = None,
        plane: Optional[str] = None,
    ) -> "System": ...
    def to_json(self, path: PathArg) -> None: ...
    @property
    def n(self) -> int: ...
    @property
    def stiffness(self) -> npt.NDArray[np.float64]: ...
    @property
    def friction(self) -> npt.NDArray[np.float64]: ...
    @property
    def mean_load(self) -> npt.NDArray[np.float64]: ...
    @property
    def amplitude(self) -> npt.NDArray[np.float64]: ...

class Result:
    """A result whose fields are attributes (``r.W_star``) and items (``r["W_star"]``)."""

    def __getattr__(self, name: str) -> Any: ...
    def __getitem__(self, name: str) -> Any: ...
    def __contains__(self, name: str) -> bool: ...
    def keys(self) -> List[str]: ...
    def to_dict(self) -> Dict[str, Any]: ...

class CycleResult:
    """The steady cycle (the fields of ``crackdamp cycle --json``)."""

    status: Literal["converged", "max_cycles", "failed"]
    guaranteed: bool
    W: Optional[float]
    W_star: Optional[float]
    beta: float
    cycles: int
    converged: bool
    initial_ramp_used: bool
    W_per_cycle: npt.NDArray[np.float64]
    W_initial: float
    state_at_g1: Dict[str, npt.NDArray[np.float64]]
    per_crack: Dict[str, npt.NDArray[Any]]
    active_margin: float
    events: int
    unverified_events: int
    unverified: List[Dict[str, Any]]
    failure: Optional[Dict[str, Any]]
    shakes_down: bool
    w_tol: float
    method: str
    method_reason: Optional[str]
    protocol: str
    large_n: Optional[Dict[str, Any]]
    trace: Optional[Dict[str, npt.NDArray[Any]]]
    model: Literal["first-order", "galerkin"]
    modes: Optional[List[int]]
    nodes: Optional[int]
    projection: Optional[Literal["galerkin", "moment"]]
    modes_capped: Optional[List[int]]
    per_node: Optional[Dict[str, npt.NDArray[Any]]]
    node_state_at_g1: Optional[Dict[str, npt.NDArray[np.float64]]]
    nodes_active_fraction: Optional[float]
    partial_slip_cracks: Optional[List[Dict[str, Any]]]
    partial_contact_cracks: Optional[List[Dict[str, Any]]]
    steady_cycle_replayed: Optional[bool]
    compare_models: Optional[Dict[str, Any]]
    def to_dict(self) -> Dict[str, Any]: ...

def generate(
    n: int,
    mean_a: float,
    *,
    box: Tuple[float, float] = (1.0, 1.0),
    seed: int = 20110101,
    target_i: Optional[float] = None,
    orientation: Union[str, float, None] = None,
    size_law: Literal["fixed", "uniform", "lognormal", "powerlaw"] = "uniform",
    size_spread: Optional[float] = None,
    size_cv: Optional[float] = None,
    power_alpha: Optional[float] = None,
    power_ratio: Optional[float] = None,
    clusters: Optional[int] = None,
    cluster_radius: Optional[float] = None,
    cluster_kind: Optional[Literal["thomas", "matern"]] = None,
    gap: float = 0.0,
    max_attempts: int = 10000,
) -> CrackSet:
    """Seeded random population, as ``crackdamp generate`` (same seed, same cracks)."""

def stiffness(
    cracks: CracksArg,
    material: Optional[Material] = None,
    *,
    mu: Optional[float] = None,
    nu: Optional[float] = None,
    plane: Optional[str] = None,
    model: ModelArg = "first-order",
    modes: ModesArg = "auto",
    mode_tol: float = 1e-06,
    compare_models: bool = False,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``(raw K, symmetric Ks)``, each ``(2N, 2N)``; with ``model="galerkin"`` ``(mode
    stiffness, node stiffness)``, each ``(2T, 2T)``."""

def elastic(
    cracks: CracksArg,
    stress: StressLike,
    *,
    matrix: Literal["raw", "symmetric"] = "symmetric",
    faces: Literal["open", "closed"] = "open",
    area: Optional[float] = None,
    material: Optional[Material] = None,
    mu: Optional[float] = None,
    nu: Optional[float] = None,
    plane: Optional[str] = None,
    model: ModelArg = "first-order",
    modes: ModesArg = "auto",
    mode_tol: float = 1e-06,
    compare_models: bool = False,
) -> Result:
    """Elastic response, as ``crackdamp elastic --json``: ``model``, ``faces``, ``v``, ``w``,
    ``sif``, ``sif_kind`` [, ``modes``, ``shear_traction``, ``normal_traction``,
    ``compliance``, ``compare``]."""

def uncoupled(
    cracks: CracksArg,
    *,
    friction: Optional[float] = None,
    s0: Optional[StressLike] = None,
    s1: Optional[StressLike] = None,
    lambda_: Optional[float] = None,
    p0: Optional[float] = None,
    case: Optional[LoadCase] = None,
    material: Optional[Material] = None,
    mu: Optional[float] = None,
    nu: Optional[float] = None,
    plane: Optional[str] = None,
    model: ModelArg = "first-order",
    modes: ModesArg = "auto",
    mode_tol: float = 1e-06,
    compare_models: bool = False,
) -> Result:
    """Eq. (44) summed: ``W``, ``W_star``, ``per_crack``, ``branches``, ``lambda_uncoupled``, ..."""

def cycle(
    cracks: Optional[CracksArg] = None,
    *,
    system: Optional[System] = None,
    friction: Optional[float] = None,
    s0: Optional[StressLike] = None,
    s1: Optional[StressLike] = None,
    p0: Optional[float] = None,
    case: Optional[LoadCase] = None,
    path: Union[ArrayLike, PathArg, None] = None,
    lambda_: float = 1.0,
    init: Union[Literal["zero", "random"], PathArg, ArrayLike, None] = None,
    seed: Optional[int] = None,
    max_cycles: int = 200,
    tol: Optional[float] = None,
    method: Literal["auto", "exact", "incremental", "large-n"] = "auto",
    steps: Optional[int] = None,
    eps: Optional[float] = None,
    coupling: Optional[Literal["full", "none"]] = None,
    trace: bool = False,
    material: Optional[Material] = None,
    mu: Optional[float] = None,
    nu: Optional[float] = None,
    plane: Optional[str] = None,
    model: ModelArg = "first-order",
    modes: ModesArg = "auto",
    mode_tol: float = 1e-06,
    compare_models: bool = False,
) -> CycleResult:
    """Steady-cycle dissipation, as ``crackdamp cycle``; releases the GIL, honours Ctrl-C."""

def shakedown(
    cracks: Optional[CracksArg] = None,
    *,
    system: Optional[System] = None,
    friction: Optional[float] = None,
    s0: Optional[StressLike] = None,
    s1: Optional[StressLike] = None,
    p0: Optional[float] = None,
    case: Optional[LoadCase] = None,
    coupling: Optional[Literal["full", "none"]] = None,
    verify: int = 0,
    seed: int = 20110101,
    method: Literal["auto", "dense", "large-n"] = "auto",
    eps: Optional[float] = None,
    gap: Optional[float] = None,
    material: Optional[Material] = None,
    mu: Optional[float] = None,
    nu: Optional[float] = None,
    plane: Optional[str] = None,
    model: ModelArg = "first-order",
    modes: ModesArg = "auto",
    mode_tol: float = 1e-06,
    compare_models: bool = False,
) -> Result:
    """Shakedown bounds, as ``crackdamp shakedown --json`` (``lambda1``, ``lambda2``, ``status``, ...)."""

def study(
    config: Union[PathArg, Dict[str, Any]],
    *,
    out: Optional[PathArg] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    area: Optional[float] = None,
    compare_models: bool = False,
) -> Result:
    """Run a study (TOML file or dict) into ``out``: ``files``, ``statuses``, ``highlights``, ``info``."""
