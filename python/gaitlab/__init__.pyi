"""Type stubs of gaitlab (see the docstrings in gaitlab/__init__.py)."""

import os
from pathlib import Path
from typing import Any, Iterable, Literal, Mapping, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

from ._errors import (
    GaitlabError as GaitlabError,
    GaitlabIOError as GaitlabIOError,
    NoGaitError as NoGaitError,
    ParameterError as ParameterError,
    SpecError as SpecError,
)

__version__: str
DEFAULT_TOL: float

Spec = str | os.PathLike[str]
#: A parameter value: a number in the spec's unit, or a string with a unit ("2deg", "20kN/m").
Value = float | int | str
#: "NAME=START:STOP:COUNT" or (NAME, START, STOP, COUNT).
Range = str | tuple[str, Value, Value, int]
Shard = tuple[int, int] | str

class LegOf(TypedDict):
    base: str
    leg: str

class ParameterInfo(TypedDict):
    name: str
    default: float
    unit: str
    doc: str
    leg: LegOf | None

class CoordinateInfo(TypedDict):
    name: str
    unit: str
    doc: str

class LegsInfo(TypedDict):
    names: list[str]
    per_leg: list[str]

class ModelInfo(TypedDict):
    name: str
    title: str
    spec_file: str
    parameters: list[ParameterInfo]
    legs: LegsInfo | None
    coordinates: list[CoordinateInfo]
    state_components: list[str]
    double_support: bool

class StudyResult:
    """CSV rows as NumPy column arrays (``columns``), ``manifest.json`` (``manifest``), the
    command's summary (``summary``) and the kept output directory (``out``)."""

    columns: dict[str, npt.NDArray[Any]]
    manifest: dict[str, Any]
    summary: str
    out: Path | None
    def __init__(
        self,
        columns: dict[str, npt.NDArray[Any]],
        manifest: dict[str, Any],
        summary: str = ...,
        out: Path | None = ...,
    ) -> None: ...
    def __getitem__(self, key: Literal["columns", "manifest"]) -> Any: ...
    def keys(self) -> list[str]: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...

def models() -> list[ModelInfo]:
    """The bundled models with their parameters (defaults, units, docs)."""

def walk(
    spec: Spec,
    *,
    tol: float = ...,
    search: str | None = ...,
    seed: int = ...,
    attempts: int = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> dict[str, Any]:
    """The periodic gait: the dict ``gaitlab walk --json`` prints."""

def simulate(
    spec: Spec,
    steps: int = ...,
    *,
    dt: float = ...,
    tol: float = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> dict[str, npt.NDArray[Any]]:
    """A simulated time series as NumPy columns (``gaitlab simulate --csv``)."""

def grf(
    spec: Spec,
    *,
    tol: float = ...,
    plot: str | os.PathLike[str] | None = ...,
    progress: bool = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> StudyResult:
    """Ground reaction forces over one stride (``gaitlab grf --csv``)."""

def sweep(
    spec: Spec,
    vary: Range,
    *,
    method: Literal["continuation", "brute"] | str = ...,
    steps: int = ...,
    keep: int = ...,
    seed: int = ...,
    shard: Shard | None = ...,
    threads: int | None = ...,
    out: str | os.PathLike[str] | None = ...,
    figure: str = ...,
    progress: bool = ...,
    tol: float = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> StudyResult:
    """One-parameter sweep (``gaitlab sweep``)."""

def domain(
    spec: Spec,
    vary: Sequence[Range] | str,
    *,
    seed: int = ...,
    shard: Shard | None = ...,
    threads: int | None = ...,
    out: str | os.PathLike[str] | None = ...,
    figure: str = ...,
    progress: bool = ...,
    tol: float = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> StudyResult:
    """Stable-walking domain over 2 or 3 parameters (``gaitlab domain``)."""

def basin(
    spec: Spec,
    grid: Sequence[Range],
    *,
    max_steps: int = ...,
    seed: int = ...,
    shard: Shard | None = ...,
    threads: int | None = ...,
    out: str | os.PathLike[str] | None = ...,
    figure: str = ...,
    progress: bool = ...,
    tol: float = ...,
    params: Mapping[str, Value] | None = ...,
    **parameters: Value,
) -> StudyResult:
    """Basin of attraction over a 2-D slice of initial states (``gaitlab basin``)."""

def merge(dirs: Iterable[str | os.PathLike[str]], out: str | os.PathLike[str]) -> StudyResult:
    """Joins ``shard=(k, n)`` outputs (``gaitlab merge``)."""

def read_study(out: str | os.PathLike[str], summary: str = ...) -> StudyResult:
    """Reads a study's output directory (CSV and manifest.json)."""

def read_csv(path: str | os.PathLike[str]) -> dict[str, npt.NDArray[Any]]:
    """Reads a gaitlab CSV file into NumPy column arrays."""
