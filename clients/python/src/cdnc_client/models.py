"""What the server answers, as dataclasses.

Each class keeps the document it came from in `raw`, so a field a newer server adds is not
lost. Times are ISO 8601 UTC strings as the server writes them; units are those of the API
(docs/api.md): metres, radians, seconds, newton-metres.
"""

from dataclasses import dataclass, field, fields
from typing import Any, Dict, Iterable, List, Mapping, Optional, Type, TypeVar

#: A JSON document as decoded: what `raw` holds.
JsonDict = Dict[str, Any]
#: A reference feasibility warning or a request's warning: {"field", "message"}.
Warning = Dict[str, str]

_T = TypeVar("_T")

#: The sample columns, in the CSV's order (t [s], x, y [m], theta [rad], v [m/s], omega, wheel
#: speeds [rad/s], torques [N·m], the reference pose, the errors e_x, e_y [m], e_theta [rad], cost).
COLUMNS = ("t", "x", "y", "theta", "v", "omega", "wheel_right", "wheel_left", "tau_right",
           "tau_left", "x_ref", "y_ref", "theta_ref", "e_x", "e_y", "e_theta", "cost")

#: The path preview's columns, in the order the server documents them (GET /api/paths/preview).
PREVIEW_COLUMNS = ("t", "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref", "wheel_right_ref",
                   "wheel_left_ref")

#: The statuses after which a run or a study no longer changes.
FINAL_STATUSES = frozenset({"done", "failed", "cancelled", "interrupted"})

PANDAS_HINT = ("to_frame() needs pandas, which is optional: pip install pandas "
               "(on Debian: apt install python3-pandas)")


def _from(cls: Type[_T], doc: Optional[Mapping[str, Any]]) -> _T:
    """An instance of dataclass `cls` from the keys of `doc` it has; the document kept in raw."""
    doc = dict(doc or {})
    names = {f.name for f in fields(cls)} - {"raw"}
    made: _T = cls(**{k: v for k, v in doc.items() if k in names}, raw=doc)  # type: ignore[call-arg]
    return made


def _frame(columns: Mapping[str, Any]) -> Any:
    try:
        import pandas  # type: ignore[import]
    except ImportError as e:
        raise ImportError(PANDAS_HINT) from e
    return pandas.DataFrame(dict(columns))


class Columns(Dict[str, List[Any]]):
    """Columns by name, each a list of equal length (`samples["x"]`); `None` stands for NaN.
    The columns come in the order the server documents (COLUMNS, PREVIEW_COLUMNS), not the
    alphabetical order of its JSON keys."""

    def __len__(self) -> int:  # the number of rows, not of columns
        return len(next(iter(self.values()), []))

    @property
    def names(self) -> List[str]:
        return list(self.keys())

    def rows(self) -> List[Dict[str, Any]]:
        """The rows, each a dict of column → value."""
        keys = list(self.keys())
        return [dict(zip(keys, row)) for row in zip(*self.values())]

    @classmethod
    def ordered(cls, doc: Optional[Mapping[str, List[Any]]], order: Iterable[str]) -> "Columns":
        """The columns of `doc`, those named in `order` first and in that order, then the rest."""
        doc = doc or {}
        columns = cls({k: doc[k] for k in order if k in doc})
        columns.update((k, v) for k, v in doc.items() if k not in columns)
        return columns

    def to_frame(self) -> Any:
        """A pandas DataFrame of the columns (pandas is optional; ImportError says how to get it)."""
        return _frame(self)


@dataclass
class Metrics:
    """The scorecard of a simulation (BASELINES.md). Position and heading figures are None when
    no sample is settled."""
    mse: Optional[float] = None
    rms_position: Optional[float] = None     # [m]
    max_position: Optional[float] = None     # [m]
    rms_heading: Optional[float] = None      # [rad]
    iae_position: Optional[float] = None     # [m·s]
    effort: Optional[float] = None           # [N²·m²·s]
    saturated: Optional[float] = None        # fraction of samples at the torque limit
    wheel_limited: Optional[float] = None    # fraction of samples at the wheel-speed limit
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Optional[Mapping[str, Any]]) -> Optional["Metrics"]:
        return None if doc is None else _from(cls, doc)


@dataclass
class Result:
    """A simulation (POST /api/simulate) or a tuning result (GET /api/runs/{id}/result).

    `samples` holds one list per column (COLUMNS); `iterations`, `swarm` and `kind` are there
    for a tuning result only (None for a simulation); `weights` are those the run used.
    `plans` (controller.kind mpc): one dict per sample, {t, objective, iterations, torques, path};
    `predictions` (an online-tuned run): per sample the [x, y] positions its best predicted.
    """
    samples: Columns
    mse: Optional[float]
    metrics: Optional[Metrics]
    outcome: Optional[str]          # completed, cancelled, diverged (None until known)
    weights: Optional[List[Optional[float]]] = None
    iterations: Optional[Columns] = None   # iteration, best_mse
    swarm: Optional[Columns] = None        # best/mean/worst_fitness, diversity, best_weights
    kind: Optional[str] = None
    # what the reference asks beyond the robot: [{"field", "message"}], [] when none applies
    warnings: List[Warning] = field(default_factory=list)
    plans: Optional[List[Dict[str, Any]]] = field(default=None, repr=False)
    predictions: Optional[List[List[List[Optional[float]]]]] = field(default=None, repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Mapping[str, Any]) -> "Result":
        def cols(key: str) -> Optional[Columns]:
            return None if doc.get(key) is None else Columns(doc[key])
        # the server's keys come sorted; the CSV's column order reads better in a table
        ordered = Columns.ordered(doc.get("samples"), COLUMNS)
        return cls(samples=ordered, mse=doc.get("mse"),
                   metrics=Metrics.parse(doc.get("metrics")), outcome=doc.get("outcome"),
                   weights=doc.get("weights"), iterations=cols("iterations"), swarm=cols("swarm"),
                   kind=doc.get("kind"), warnings=doc.get("warnings") or [], plans=doc.get("plans"),
                   predictions=doc.get("predictions"), raw=dict(doc))

    def to_frame(self) -> Any:
        """The samples as a pandas DataFrame, a column per name of COLUMNS (pandas is optional)."""
        return _frame(self.samples)


@dataclass
class Run:
    """A run: GET /api/runs/{id} gives every field, a page of GET /api/runs the summary ones
    (config, weights, started, finished and error are then None)."""
    id: str
    status: str                     # queued, running, done, failed, cancelled, interrupted
    progress: float = 0.0           # 0 … 1
    mse: Optional[float] = None
    created: Optional[str] = None
    started: Optional[str] = None
    finished: Optional[str] = None
    kind: Optional[str] = None
    group: Optional[int] = None     # the compare group, if any
    label: Optional[str] = None
    config: Optional[Dict[str, Any]] = field(default=None, repr=False)
    realtime_factor: Optional[float] = None
    weights: Optional[List[Optional[float]]] = None
    outcome: Optional[str] = None
    error: Optional[str] = None
    metrics: Optional[Metrics] = None
    # what the reference asks beyond the robot: [{"field", "message"}] (the detail only)
    warnings: Optional[List[Warning]] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Mapping[str, Any]) -> "Run":
        run = _from(cls, doc)
        run.metrics = Metrics.parse(doc.get("metrics"))
        return run

    @property
    def is_final(self) -> bool:
        """True once the run no longer changes (done, failed, cancelled or interrupted)."""
        return self.status in FINAL_STATUSES


@dataclass
class Comparison:
    """POST /api/compare: the group id and one run id per controller kind."""
    group: int
    runs: List[str]
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Controller:
    """A controller kind from GET /api/controllers: its parameters, units, default gains (None
    for cdnc, which has none) and default PSO box."""
    kind: str
    parameters: List[str]
    units: List[str]
    defaults: Optional[List[float]]
    lower: List[float]
    upper: List[float]
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Study:
    """A robustness study. The list (GET /api/studies) fills the entry fields; GET
    /api/studies/{id} adds what it varies and, once done, `summary`."""
    id: str
    status: str
    progress: float = 0.0
    trials: int = 0
    completed: int = 0
    failed: int = 0
    run: Optional[str] = None
    created: Optional[str] = None
    started: Optional[str] = None
    finished: Optional[str] = None
    kind: Optional[str] = None
    seed: Optional[int] = None
    tune: Optional[bool] = None
    fields: Optional[List[str]] = None
    failure: Optional[Dict[str, float]] = None
    base: Optional[Dict[str, Any]] = field(default=None, repr=False)
    weights: Optional[List[Optional[float]]] = None
    error: Optional[str] = None
    summary: Optional[Dict[str, Any]] = field(default=None, repr=False)
    # the request's warnings (tune false for a run tuned on-line), then the base's reference
    # feasibility warnings (the detail only)
    warnings: Optional[List[Warning]] = None
    # the document the study was made from, every field given: start_study(study.request)
    # gives the same trials, byte for byte (the detail only)
    request: Optional[Dict[str, Any]] = field(default=None, repr=False)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Mapping[str, Any]) -> "Study":
        return _from(cls, doc)

    @property
    def is_final(self) -> bool:
        return self.status in FINAL_STATUSES


@dataclass
class Trial:
    """One trial of a study: the values drawn, how it ended, whether it failed the criteria, its
    metrics and (trials 0–99 in events only) its decimated x–y path."""
    trial: int
    values: Dict[str, float]
    outcome: str
    failed: bool
    metrics: Optional[Metrics]
    path: Optional[List[List[Optional[float]]]] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Mapping[str, Any]) -> "Trial":
        trial = _from(cls, doc)
        trial.metrics = Metrics.parse(doc.get("metrics"))
        return trial


@dataclass
class PathPreview:
    """POST /api/paths/preview: the reference a trajectory gives, without a run. `samples` holds
    PREVIEW_COLUMNS in that order; `warnings` what the reference asks beyond the robot."""
    samples: Columns
    duration: float                 # [s]
    sample_time: float              # [s]
    warnings: List[Warning] = field(default_factory=list)
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, doc: Mapping[str, Any]) -> "PathPreview":
        return cls(samples=Columns.ordered(doc.get("samples"), PREVIEW_COLUMNS),
                   duration=doc["duration"], sample_time=doc["sample_time"],
                   warnings=doc.get("warnings") or [], raw=dict(doc))

    def __getitem__(self, key: str) -> Any:
        """preview["samples"], preview["warnings"] …: the dict this used to be."""
        if key == "samples":
            return self.samples
        return self.raw[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self[key] if key == "samples" or key in self.raw else default


def trials_frame(trials: Iterable[Trial]) -> Any:
    """The trials as a pandas DataFrame: trial, outcome, failed, one column per varied value and
    one per metric (pandas is optional)."""
    rows: List[Dict[str, Any]] = []
    for t in trials:
        row = {"trial": t.trial, "outcome": t.outcome, "failed": t.failed}
        row.update(t.values)
        row.update({k: v for k, v in (t.metrics.raw if t.metrics else {}).items()})
        rows.append(row)
    keys = list(dict.fromkeys(k for row in rows for k in row))
    return _frame({k: [row.get(k) for row in rows] for k in keys})
