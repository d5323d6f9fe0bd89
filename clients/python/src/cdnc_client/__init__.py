"""cdnc_client: the Python client of cdnc-server.

    from cdnc_client import Client
    client = Client("http://127.0.0.1:8080")
    run = client.wait(client.start_run({"pso": {"iterations": 5}}))
    print(client.result(run.id).metrics)
"""

from .client import DEFAULT_URL, LEFT_OUT, OPERATIONS, Client
from .errors import (ApiError, Busy, CdncError, ConfigError, Conflict, ConnectionFailed,
                     NotFound, Unauthorized)
from .events import Done, Event, Iteration, Sample, Status, Swarm, TrialEvent
from .models import (COLUMNS, FINAL_STATUSES, Columns, Comparison, Controller, Metrics, Result,
                     Run, Study, Trial, trials_frame)

__version__ = "0.1.0"

__all__ = [
    "Client", "DEFAULT_URL", "OPERATIONS", "LEFT_OUT",
    "CdncError", "ApiError", "ConfigError", "NotFound", "Conflict", "Busy", "Unauthorized",
    "ConnectionFailed",
    "Event", "Status", "Sample", "Iteration", "Swarm", "TrialEvent", "Done",
    "COLUMNS", "FINAL_STATUSES", "Columns", "Metrics", "Result", "Run", "Comparison",
    "Controller", "Study", "Trial", "trials_frame",
]
