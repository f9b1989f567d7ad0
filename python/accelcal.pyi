"""Calibration of tri-axial accelerometers (centrifuge and gravity-field methods).

One call, ``calibrate``, reads the data (a path, a numpy array, a pandas DataFrame, or a list of
``(data, plan)`` pairs for a joint fit) and returns a ``Calibration``: the core's calibration record,
the same for the same input and options as ``accelcal calibrate ... --json`` writes.
"""

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

from typing_extensions import Unpack

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
#: A path, an N×3 / N×4 (time first) array, or a pandas DataFrame.
Data = Union[PathLike, npt.ArrayLike, Any]
#: A preset name (centrifuge12, tumble6, free), a plan TOML file, or a Plan.
PlanLike = Union[str, "os.PathLike[str]", "Plan"]
#: Called with (done, total): bytes of a file or rows of an array.
Progress = Callable[[int, int], object]

class AccelcalError(ValueError):
    """Bad input or options; the message names the file and line, the row, or the keyword."""

class RefusedError(AccelcalError):
    """The data does not fit its plan; the message names the plan to try."""

class Calibration:
    """A calibration and everything shown or written about it (the core's record)."""

    @property
    def bias(self) -> npt.NDArray[np.float64]:
        """U0, the output at zero input (output unit), x y z."""
    @property
    def matrix(self) -> npt.NDArray[np.float64]:
        """K (output unit per g), 3×3, row = output axis, column = input axis."""
    @property
    def k2(self) -> Optional[npt.NDArray[np.float64]]:
        """Own-axis second-order terms (output unit per g²), or None for a linear model."""
    @property
    def covariance(self) -> Optional[npt.NDArray[np.float64]]:
        """Combined covariance (k = 1) in ``parameter_names`` order, or None."""
    @property
    def parameter_names(self) -> List[str]: ...
    @property
    def u(self) -> Dict[str, float]:
        """Standard uncertainties by parameter name (U0x, k_xx, k_yx, ..., k2_x)."""
    @property
    def budget(self) -> Optional[Dict[str, Any]]:
        """The GUM uncertainty budget: the JSON's uncertainty_scope, uncertainty_budget,
        coverage_factor, expanded, parameter_names and covariance."""
    @property
    def fit(self) -> Optional[Dict[str, Any]]:
        """The fit summary, as in the calibration JSON."""
    @property
    def thermal(self) -> Optional[Dict[str, Any]]:
        """The thermal model (``calibrate(..., thermal=True)``), or None: reference_c (T_ref, °C),
        range_c (the calibrated range), temperatures_c, degrees (each group's), coefficients (dicts
        of parameter, degree, value, u: the coefficient of (T − T_ref)^degree), channels, adequate,
        selection, uncertainty (what each u covers), as the calibration JSON's "thermal"."""
    @property
    def warnings(self) -> List[str]: ...
    @property
    def findings(self) -> List[Dict[str, Any]]:
        """The sessions' findings: kind, severity, message, plateaus."""
    @property
    def adequate(self) -> Optional[bool]:
        """Whether the model passed its χ² test (None without plateau variances)."""
    @property
    def model(self) -> str:
        """"linear" or "quadratic"."""
    @property
    def method(self) -> str:
        """"lsq", "paper", "ferraris" or "ellipsoid"."""
    @property
    def plan(self) -> str:
        """The name of the plan fitted."""
    @property
    def gravity(self) -> float: ...
    @property
    def unit(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def meta(self) -> Dict[str, str]: ...
    @property
    def plateaus(self) -> List[Dict[str, Any]]: ...
    @property
    def headline_error(self) -> Optional[float]: ...
    def to_json(self) -> str:
        """The version 2 calibration JSON (the CLI's ``--json`` for the same input and options)."""
    @staticmethod
    def from_json(text: str) -> "Calibration": ...
    def compensate(
        self, array: npt.ArrayLike, temperature: Optional[Union[float, npt.ArrayLike]] = None
    ) -> npt.NDArray[np.float64]:
        """Inputs in g (N×3, or 3) for outputs ``array``: the model's inverse. A thermal calibration
        needs ``temperature`` (°C, one value or one per row) and warns (UserWarning) with the count of
        rows outside its calibrated range; one without a thermal model refuses a temperature."""
    def to_imucal(self) -> str:
        """imucal's calibration JSON (linear models only)."""
    def report(self, path: Optional[PathLike] = None) -> Optional[str]:
        """The HTML report, written to ``path`` or returned."""
    def certificate(self, path: Optional[PathLike] = None, meta: Optional[Mapping[str, str]] = None) -> Optional[str]:
        """The calibration certificate (HTML, A4), written to ``path`` or returned."""
    def _repr_html_(self) -> str: ...

class Plan:
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def rig(self) -> str: ...
    @property
    def gravity(self) -> float: ...
    @property
    def positions(self) -> List[str]: ...
    @property
    def steps(self) -> List[Tuple[str, List[float]]]: ...
    def to_toml(self) -> str: ...

class ReadingKeywords(TypedDict, total=False):
    """How to read the data and find its plateaus: the reading and detection flags of the CLI."""

    columns: Union[str, Sequence[str], None]
    label: Optional[str]
    rate: Optional[float]
    gravity: Optional[float]
    allow_partial: bool
    white_noise_type_a: bool
    delimiter: Optional[str]
    rate_column: Optional[str]
    temperature_column: Optional[str]
    min_duration: Optional[float]
    noise: Optional[float]
    settle: Optional[float]
    band: Optional[float]
    max_error: Optional[float]
    max_tilt: Optional[float]
    #: How messages name an array or DataFrame.
    name: Optional[str]
    progress: Optional[Progress]

class SolvingKeywords(ReadingKeywords, total=False):
    """The solver flags of ``accelcal calibrate`` (besides method, model, unit and meta)."""

    exclude: Union[str, Sequence[str], None]
    rails: Optional[Tuple[float, float]]
    outlier_threshold: Optional[float]
    allow_exact: bool
    thermal: bool
    reference_temperature: Optional[float]

def calibrate(
    data: Union[Data, Sequence[Union[Data, Tuple[Data, Optional[PlanLike]]]]],
    plan: Optional[PlanLike] = None,
    method: Optional[str] = "lsq",
    model: Optional[str] = "auto",
    columns: Union[str, Sequence[str], None] = None,
    label: Optional[str] = None,
    rate: Optional[float] = None,
    gravity: Optional[float] = None,
    unit: Optional[str] = None,
    meta: Optional[Mapping[str, object]] = None,
    **keywords: Unpack[SolvingKeywords],
) -> Calibration:
    """Calibrates from ``data``; keywords are the flags of ``accelcal calibrate``. ``unit=None``: the
    output unit the core guesses from the data, as the CLI and the page do (counts for integer samples,
    m/s² or g by the length at rest, else V)."""

def detect(data: Data, plan: Optional[PlanLike] = None, **keywords: Unpack[ReadingKeywords]) -> Dict[str, Any]:
    """The plateaus of ``data`` for its plan: plan, plan_choice, plateaus, findings, report."""

def plans() -> List[str]: ...
def sniff(name: str, head: bytes, label: Optional[str] = None) -> Dict[str, Optional[str]]:
    """What a file is (the CLI's decision): kind, description and label column."""

def plan(name_or_toml: str, gravity: Optional[float] = None) -> Plan: ...
def simulate(
    plan: str = "centrifuge12",
    *,
    seed: int = 1,
    rate: Optional[float] = None,
    hold: Optional[float] = None,
    noise: Optional[float] = None,
    linear: bool = False,
    time: bool = True,
    gravity: Optional[float] = None,
) -> npt.NDArray[np.float64]:
    """A simulated campaign: N×4 (t, ux, uy, uz), or N×3 without time."""
