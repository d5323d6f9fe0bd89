"""Server-sent events as typed Python objects, and the parser of the text/event-stream format.

A run streams `status`, `sample`, `iteration`, `swarm`, `plan` (kind mpc), `prediction` (an
on-line tuned run) and `done`; a study `status`, `trial` and `done`. Every event carries the
stream's `id` (1, 2, 3 …), which is what a reconnection sends back as Last-Event-ID. An event
type this client does not know arrives as `Event` with its data (EVENT_TYPES lists the known).
"""

from dataclasses import dataclass, field, fields
from typing import Any, Dict, Iterable, Iterator, List, Optional, Tuple, Type, Union

from .models import Metrics, Trial, Warning


@dataclass
class Event:
    """An event of a type this client does not know: its id, type and decoded data."""
    id: int
    type: str
    data: Any = None


@dataclass
class Status:
    """The run's or study's status changed, or its progress passed a whole percent."""
    id: int
    status: str
    progress: float = 0.0
    completed: Optional[int] = None   # studies only
    failed: Optional[int] = None      # studies only
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "status"


@dataclass
class Sample:
    """One real sample as the tuned controller drives the plant (the CSV's 17 columns)."""
    id: int
    t: float                # [s]
    x: float                # [m]
    y: float                # [m]
    theta: float            # [rad]
    v: float                # [m/s]
    omega: float            # [rad/s]
    wheel_right: float      # [rad/s]
    wheel_left: float       # [rad/s]
    tau_right: float        # [N·m]
    tau_left: float         # [N·m]
    x_ref: float            # [m]
    y_ref: float            # [m]
    theta_ref: float        # [rad]
    e_x: float              # [m]
    e_y: float              # [m]
    e_theta: float          # [rad]
    cost: float
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "sample"


@dataclass
class Iteration:
    """One offline PSO iteration: its number and the best MSE so far (None while infinite)."""
    id: int
    iteration: int
    best_mse: Optional[float]
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "iteration"


@dataclass
class Swarm:
    """The swarm after one offline iteration (`iteration`) or one online sample (`t`)."""
    id: int
    best_fitness: Optional[float]
    mean_fitness: Optional[float]
    worst_fitness: Optional[float]
    diversity: Optional[float]
    best_weights: List[Optional[float]]
    iteration: Optional[int] = None
    t: Optional[float] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "swarm"


@dataclass
class Plan:
    """kind mpc: the plan of one sample, sent before its Sample: the objective, the solver's
    iterations, the planned torques [[tau_right, tau_left], …] [N·m] and the predicted path
    [[x, y], …] [m], and the solve's wall time [s] (the one figure that is not deterministic)."""
    id: int
    t: float
    objective: Optional[float]
    iterations: int
    torques: List[List[Optional[float]]]
    path: List[List[Optional[float]]]
    solve_seconds: Optional[float] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "plan"


@dataclass
class Prediction:
    """An on-line tuned run: the horizon its best particle predicted at sample time `t`, as
    [[x, y], …] [m], sent before that Sample."""
    id: int
    t: float
    path: List[List[Optional[float]]]
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "prediction"


@dataclass
class TrialEvent(Trial):
    """One trial of a study, in trial order: a Trial (trials 0–99 with their decimated `path`)
    and the event's id."""
    id: Optional[int] = None
    type = "trial"


@dataclass
class Done:
    """The last event: how the run or study ended. The stream ends after it."""
    id: int
    status: str
    mse: Optional[float] = None          # runs
    metrics: Optional[Metrics] = None    # runs
    completed: Optional[int] = None      # studies
    failed: Optional[int] = None         # studies
    error: Optional[str] = None
    warnings: Optional[List[Warning]] = None  # runs: the reference's feasibility warnings
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)
    type = "done"


#: Every event the client types: one of these, or Event for a type it does not know.
AnyEvent = Union[Event, Status, Sample, Iteration, Swarm, Plan, Prediction, TrialEvent, Done]

_CLASSES: Tuple[Type[Any], ...] = (Status, Sample, Iteration, Swarm, Plan, Prediction, TrialEvent, Done)
#: event type → its class (tests/client checks that the server sends no other type).
EVENT_TYPES: Dict[str, Type[Any]] = {cls.type: cls for cls in _CLASSES}


def typed_event(event_id: Optional[int], event_type: str, data: Any) -> AnyEvent:
    """The dataclass for one decoded event; `Event` for a type without one."""
    cls = EVENT_TYPES.get(event_type)
    if cls is None or not isinstance(data, dict) or event_id is None:
        return Event(event_id if event_id is not None else 0, event_type, data)
    names = {f.name for f in fields(cls)} - {"id", "raw"}
    event: AnyEvent = cls(id=event_id, **{k: v for k, v in data.items() if k in names}, raw=data)
    if isinstance(event, (Done, TrialEvent)):
        event.metrics = Metrics.parse(data.get("metrics"))
    return event


def parse_stream(lines: Iterable[bytes]) -> Iterator[Tuple[Optional[str], str, str]]:
    """(id, type, data text) per event of an iterable of text/event-stream lines (bytes).

    Follows the WHATWG rules the server relies on: `field: value` lines, a blank line ends an
    event, lines starting with ':' are comments (keep-alives), several data lines join with a
    newline. An event cut off before its blank line is not yielded: a resumed stream sends it
    again.
    """
    event_id: Optional[str] = None
    event_type = "message"
    data: List[str] = []
    for raw in lines:
        line = raw.decode("utf-8").rstrip("\r\n")
        if not line:
            if data:
                yield event_id, event_type, "\n".join(data)
            event_type, data = "message", []
            continue
        if line.startswith(":"):
            continue
        name, _, value = line.partition(":")
        value = value[1:] if value.startswith(" ") else value
        if name == "id":
            event_id = value
        elif name == "event":
            event_type = value
        elif name == "data":
            data.append(value)
