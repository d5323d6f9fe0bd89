"""cdnc_client: the Python client of cdnc-server.

    from cdnc_client import Client
    client = Client("http://127.0.0.1:8080")
    run = client.wait(client.start_run({"pso": {"iterations": 5}}))
    print(client.result(run.id).metrics)
"""

from .client import DEFAULT_URL, LEFT_OUT, OPERATIONS, Client
from .errors import (ApiError, Busy, CdncError, ConfigError, Conflict, ConnectionFailed,
                     Forbidden, NotFound, Unauthorized)
from .events import (EVENT_TYPES, AnyEvent, Done, Event, Iteration, Plan, Prediction, Sample,
                     Status, Swarm, TrialEvent)
from .models import (COLUMNS, FINAL_STATUSES, PREVIEW_COLUMNS, Columns, Comparison, Controller,
                     Metrics, PathPreview, Result, Run, Study, Trial, trials_frame)

__version__ = "0.1.0"

__all__ = [
    "Client", "DEFAULT_URL", "OPERATIONS", "LEFT_OUT",
    "CdncError", "ApiError", "ConfigError", "NotFound", "Conflict", "Busy", "Unauthorized",
    "Forbidden", "ConnectionFailed",
    "Event", "Status", "Sample", "Iteration", "Swarm", "Plan", "Prediction", "TrialEvent", "Done",
    "AnyEvent", "EVENT_TYPES",
    "COLUMNS", "PREVIEW_COLUMNS", "FINAL_STATUSES", "Columns", "Metrics", "Result", "Run",
    "Comparison", "Controller", "Study", "Trial", "PathPreview", "trials_frame",
]
