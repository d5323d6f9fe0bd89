"""The HTTP client: one method per route of cdnc-server's API (web/openapi.json).

- Standard library only (urllib); one short-lived connection per request.
- A 503 is retried after its Retry-After (capped by `max_retry_wait`) up to `retries` times,
  then raises Busy. Every other error status raises at once (errors.py).
- Event streams resume with Last-Event-ID after a dropped connection; an id already yielded is
  never yielded again.
"""

import http.client
import json
import os
import time
import urllib.error
import urllib.parse
import urllib.request
from typing import IO, Any, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Union

from . import errors
from .events import AnyEvent, Done, parse_stream, typed_event
from .models import (Comparison, Controller, PathPreview, Result, Run, Study, Trial, _from)

#: A run or study id as the methods take it: 7, "7", or a Run or Study.
Id = Union[int, str, Run, Study]
#: A (partial) configuration or study document.
Document = Mapping[str, Any]

DEFAULT_URL = "http://127.0.0.1:8080"

#: operationId of web/openapi.json → the Client method that calls it. tests/client checks that
#: every operation of the server's document is here or in LEFT_OUT.
OPERATIONS = {
    "health": "health",
    "getSession": "session",
    "getConfig": "config",
    "previewPath": "preview_path",
    "listControllers": "controllers",
    "simulate": "simulate",
    "startRun": "start_run",
    "listRuns": "runs",
    "compare": "compare",
    "getRun": "run",
    "cancelRun": "cancel",
    "getResult": "result",
    "getResultCsv": "result_csv",
    "streamEvents": "events",
    "openapi": "openapi",
    "metrics": "metrics",
    "startStudy": "start_study",
    "listStudies": "studies",
    "getStudy": "study",
    "cancelStudy": "cancel_study",
    "getStudyTrials": "trials",
    "getStudyPaths": "study_paths",
    "streamStudyEvents": "study_events",
}

#: Operations deliberately without a method, and why.
LEFT_OUT = {
    "docs": "an HTML page (Swagger UI) for people; openapi() returns the document it renders",
    # The browser's session: a script sends its token as a Bearer header on every request.
    "signIn": "the dashboard's sign-in form; a script sends Authorization: Bearer instead",
    "signOut": "ends a browser session; a script's Bearer token has no session to end",
    # The optimiser comparison (docs/tuning.md) is a batch job with its own page; scripts run it
    # as `cdnc optimizers` (or on Slurm), whose lines a dict reader takes as they are.
    "startOptimizerComparison": "a batch job with a page of its own: `cdnc optimizers`, or the route itself",
    "listOptimizerComparisons": "a batch job with a page of its own: `cdnc optimizers`, or the route itself",
    "getOptimizerComparison": "a batch job with a page of its own: `cdnc optimizers`, or the route itself",
    "cancelOptimizerComparison": "a batch job with a page of its own: `cdnc optimizers`, or the route itself",
}

#: The longest single ?wait= long poll (seconds); wait() repeats it until its own timeout.
LONG_POLL_SECONDS = 30


class Client:
    """A connection to one cdnc-server.

    base_url        the server, e.g. "http://127.0.0.1:8080" (a trailing / is fine)
    token           sent as `Authorization: Bearer TOKEN`; default: the CDNC_TOKEN variable
    timeout         seconds a request (or a silent event stream) may take before it fails
    retries         how many times a 503 is retried before Busy is raised
    max_retry_wait  the longest sleep [s] before a retry, whatever Retry-After says
    max_reconnects  how many reconnections in a row an event stream tries without new events
    """

    def __init__(self, base_url: str = DEFAULT_URL, token: Optional[str] = None,
                 timeout: float = 30.0, retries: int = 3, max_retry_wait: float = 30.0,
                 max_reconnects: int = 5, reconnect_delay: float = 0.5) -> None:
        self.base_url = base_url.rstrip("/")
        self.token = token if token is not None else (os.environ.get("CDNC_TOKEN") or None)
        self.timeout = timeout
        self.retries = retries
        self.max_retry_wait = max_retry_wait
        self.max_reconnects = max_reconnects
        self.reconnect_delay = reconnect_delay
        self._long_poll = True  # False once the server refused ?wait= (400 naming it)
        # A server on this machine is reached directly even when http_proxy is set (urllib
        # would send it to the proxy unless no_proxy lists it); others follow the environment.
        host = urllib.parse.urlsplit(self.base_url).hostname or ""
        local = host in ("localhost", "::1") or host.startswith("127.")
        self._opener = urllib.request.build_opener(*([urllib.request.ProxyHandler({})] if local else []))

    def __repr__(self) -> str:
        return f"Client({self.base_url!r})"

    # ---- transport ----

    def _url(self, path: str, query: Optional[Mapping[str, Any]] = None) -> str:
        query = {k: v for k, v in (query or {}).items() if v is not None}
        return self.base_url + path + ("?" + urllib.parse.urlencode(query) if query else "")

    def _open(self, method: str, path: str, body: Any = None,
              query: Optional[Mapping[str, Any]] = None, headers: Optional[Mapping[str, str]] = None,
              timeout: Optional[float] = None, retry: bool = True) -> Any:
        """The open response of a 2xx answer, retrying 503s (unless not `retry`); raises for
        everything else."""
        url = self._url(path, query)
        data = None if body is None else json.dumps(body, allow_nan=False).encode("utf-8")
        head = {"Accept": "application/json"}
        if data is not None:
            head["Content-Type"] = "application/json"
        if self.token:
            head["Authorization"] = "Bearer " + self.token
        head.update(headers or {})
        attempt = 0
        while True:
            request = urllib.request.Request(url, data=data, method=method, headers=head)
            try:
                return self._opener.open(request, timeout=timeout or self.timeout)
            except urllib.error.HTTPError as e:
                error = self._error(e, url)
                if not isinstance(error, errors.Busy) or not retry or attempt >= self.retries:
                    raise error from None
                attempt += 1
                wait = error.retry_after if error.retry_after is not None else 1.0
                time.sleep(min(max(wait, 0.0), self.max_retry_wait))
            except (urllib.error.URLError, http.client.HTTPException, OSError) as e:
                reason = getattr(e, "reason", None) or e
                raise errors.ConnectionFailed(url, reason) from None  # the reason is in the message

    @staticmethod
    def _error(e: urllib.error.HTTPError, url: str) -> errors.ApiError:
        text = e.read().decode("utf-8", "replace")
        try:
            doc = json.loads(text)
        except ValueError:
            doc = None
        if not isinstance(doc, dict):
            doc = {"error": text.strip() or e.reason, "field": None}
        message, field = doc.get("error", str(e.reason)), doc.get("field")
        if e.code == 503:
            retry_after = None
            header = e.headers.get("Retry-After") if e.headers else None
            if header is not None:
                try:
                    retry_after = float(header)
                except ValueError:
                    retry_after = None  # an HTTP date: retry after the default pause
            return errors.Busy(503, message, field, url, doc, retry_after)
        return errors.error_for(e.code, message, field, url, doc)

    def _read(self, method: str, path: str, body: Any = None,
              query: Optional[Mapping[str, Any]] = None, timeout: Optional[float] = None,
              retry: bool = True) -> bytes:
        url = self._url(path, query)
        with self._open(method, path, body, query, timeout=timeout, retry=retry) as res:
            try:
                payload = res.read()
            except (http.client.HTTPException, OSError) as e:
                raise errors.ConnectionFailed(url, e) from e
            return bytes(payload)

    def _json(self, method: str, path: str, body: Any = None,
              query: Optional[Mapping[str, Any]] = None, timeout: Optional[float] = None,
              retry: bool = True) -> Any:
        return json.loads(self._read(method, path, body, query, timeout, retry))

    def _text(self, path: str) -> str:
        return self._read("GET", path).decode("utf-8")

    # ---- service and configuration ----

    def health(self) -> Dict[str, Any]:
        """{"status": "ok", "version": …} while the server runs."""
        doc: Dict[str, Any] = self._json("GET", "/api/health")
        return doc

    def session(self) -> Dict[str, Any]:
        """{"role": "read" | "full", "auth": bool}: what this client's token may do, and whether
        the server asks for a token at all."""
        doc: Dict[str, Any] = self._json("GET", "/api/session")
        return doc

    def openapi(self) -> Dict[str, Any]:
        """The server's OpenAPI 3.1 document (a dict)."""
        doc: Dict[str, Any] = self._json("GET", "/api/openapi.json")
        return doc

    def metrics(self) -> str:
        """The Prometheus metrics, as the exposition text."""
        return self._text("/metrics")

    def config(self, kind: Optional[str] = None, trajectory: Optional[str] = None) -> Dict[str, Any]:
        """The default configuration (a dict), or that of controller `kind` (cdnc, kanayama,
        ramsete, mpc) with its PSO box filled in, and/or of trajectory kind `trajectory`
        (paper, circle, figure8, waypoints) with that kind's fields."""
        doc: Dict[str, Any] = self._json("GET", "/api/config", query={"kind": kind, "trajectory": trajectory})
        return doc

    def preview_path(self, trajectory: Document, **config: Any) -> PathPreview:
        """The reference a trajectory gives, without a run: {"samples": {"t", "x_ref", "y_ref",
        "theta_ref", "v_ref", "omega_ref", "wheel_right_ref", "wheel_left_ref"} (a Columns),
        "duration", "sample_time", "warnings": [{"field", "message"}]}.

        `trajectory` is the configuration's trajectory object, e.g. {"kind": "waypoints",
        "points": [[0, 0], [2, 0], [3, 1]]}; other sections (robot=, sample_time=) may follow
        as keywords, since they shape the reference and its warnings.
        """
        body = dict(config)
        body["trajectory"] = dict(trajectory)
        return PathPreview.parse(self._json("POST", "/api/paths/preview", body))

    def controllers(self) -> List[Controller]:
        """The controller kinds: a list of Controller (parameters, units, defaults, box)."""
        doc = self._json("GET", "/api/controllers")
        return [_from(Controller, c) for c in doc["controllers"]]

    # ---- simulations and runs ----

    def simulate(self, config: Optional[Document] = None, weights: Optional[Sequence[float]] = None,
                 torques: Optional[Sequence[Sequence[float]]] = None) -> Result:
        """One simulation, answered at once: a Result.

        `config` is a partial configuration (it merges over the defaults); `weights` (closed
        loop) or `torques` ([[tau_right, tau_left], …], open loop) may also be inside it.
        """
        body = dict(config or {})
        if weights is not None:
            body["weights"] = list(weights)
        if torques is not None:
            body["torques"] = [list(pair) for pair in torques]
        return Result.parse(self._json("POST", "/api/simulate", body))

    def start_run(self, config: Optional[Document] = None, label: Optional[str] = None,
                  realtime_factor: Optional[float] = None) -> str:
        """Queues a tuning run and returns its id (a string). `label` tags it for runs(label=)."""
        body = dict(config or {})
        if label is not None:
            body["label"] = label
        if realtime_factor is not None:
            body["realtime_factor"] = realtime_factor
        return str(self._json("POST", "/api/runs", body)["id"])

    def run(self, run_id: Id) -> Run:
        """The run's status, configuration and, once done, tuned weights: a Run."""
        return Run.parse(self._json("GET", f"/api/runs/{_id(run_id)}"))

    def wait(self, run_id: Id, timeout: Optional[float] = None, poll: float = 0.25) -> Run:
        """Waits until the run is final (done, failed, cancelled, interrupted) and returns it.

        Uses the server's long poll (?wait=S) and falls back to polling every `poll` seconds
        when the server refuses it (400) or answers at once. Raises TimeoutError after `timeout`
        seconds (None: no limit). A failed run is returned, not raised: look at run.status.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        path = f"/api/runs/{_id(run_id)}"
        while True:
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                raise TimeoutError(f"run {run_id} did not finish within {timeout} s")
            # ?wait= takes whole seconds: under one second left, a plain request keeps the timeout
            if self._long_poll and (remaining is None or remaining >= 1):
                seconds = LONG_POLL_SECONDS if remaining is None else min(LONG_POLL_SECONDS, int(remaining))
                began: Optional[float] = time.monotonic()
                try:
                    run = Run.parse(self._json("GET", path, query={"wait": seconds},
                                               timeout=self.timeout + seconds, retry=False))
                except errors.ConfigError as e:
                    if e.field != "wait":
                        raise
                    self._long_poll = False  # an older server: poll instead
                    continue
                except errors.Busy:
                    # a long poll holds a connection like an event stream and counts against
                    # the server's stream limit; a plain request is still answered
                    run = self.run(run_id)
                    began = None
                if run.is_final:
                    return run
                if began is None or time.monotonic() - began < seconds / 2:  # answered at once
                    time.sleep(_pause(poll, deadline))
            else:
                run = self.run(run_id)
                if run.is_final:
                    return run
                time.sleep(_pause(poll, deadline))

    def result(self, run_id: Id) -> Result:
        """The tuning result of a done run (Conflict while it is not done)."""
        return Result.parse(self._json("GET", f"/api/runs/{_id(run_id)}/result"))

    def result_csv(self, run_id: Id) -> str:
        """The result's samples as CSV text (the header, then one row per sample)."""
        return self._text(f"/api/runs/{_id(run_id)}/result.csv")

    def cancel(self, run_id: Id) -> Run:
        """Cancels a queued or running run and returns it (Conflict if it is already final)."""
        return Run.parse(self._json("DELETE", f"/api/runs/{_id(run_id)}"))

    def runs(self, limit: Optional[int] = None, before: Optional[Union[int, str]] = None,
             group: Optional[int] = None, label: Optional[str] = None) -> Iterator[Run]:
        """Every run, newest first, as Run summaries, fetching pages as the iteration needs them.

        limit   runs per page (the server's default 100, at most 1000): not a total; take the
                first n with itertools.islice(client.runs(), n)
        before  start below this run id; group: one compare group; label: runs with this label
        """
        while True:
            page = self._json("GET", "/api/runs", query={"limit": limit, "before": before,
                                                         "group": group, "label": label})
            for doc in page["runs"]:
                yield Run.parse(doc)
            before = page.get("next_before")
            if before is None:
                return

    def compare(self, config: Optional[Document] = None, label: Optional[str] = None) -> Comparison:
        """Starts one run per controller kind on one configuration: a Comparison (group, runs).
        `label` tags the three runs, as for start_run."""
        body = dict(config or {})
        if label is not None:
            body["label"] = label
        doc = self._json("POST", "/api/compare", body)
        return Comparison(group=doc["group"], runs=list(doc["runs"]), raw=doc)

    def events(self, run_id: Id, last_event_id: Optional[Union[int, str]] = None) -> Iterator[AnyEvent]:
        """The run's events as they arrive (Status, Sample, Iteration, Swarm, … and Done last).

        A dropped connection is resumed with Last-Event-ID; the iteration ends after Done.
        `last_event_id` starts after that id instead of at the first event.
        """
        return self._events(f"/api/runs/{_id(run_id)}/events", last_event_id)

    # ---- studies ----

    def start_study(self, doc: Document) -> str:
        """Queues a robustness study (the study document, with `base` or `run`); returns its id."""
        return str(self._json("POST", "/api/studies", dict(doc))["id"])

    def study(self, study_id: Id) -> Study:
        """The study: status, progress, what it varies and, once done, its summary."""
        return Study.parse(self._json("GET", f"/api/studies/{_id(study_id)}"))

    def wait_study(self, study_id: Id, timeout: Optional[float] = None, poll: float = 0.25) -> Study:
        """Polls until the study is final and returns it; TimeoutError after `timeout` s."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            study = self.study(study_id)
            if study.is_final:
                return study
            if deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError(f"study {study_id} did not finish within {timeout} s")
            time.sleep(_pause(poll, deadline))

    def studies(self) -> List[Study]:
        """Every study, newest first (a list of Study entries)."""
        return [Study.parse(d) for d in self._json("GET", "/api/studies")["studies"]]

    def cancel_study(self, study_id: Id) -> Study:
        """Cancels a queued or running study and returns it (Conflict if already final)."""
        return Study.parse(self._json("DELETE", f"/api/studies/{_id(study_id)}"))

    def trials(self, study_id: Id) -> List[Trial]:
        """The trials reported so far, in trial order: a list of Trial."""
        text = self._text(f"/api/studies/{_id(study_id)}/trials")
        return [Trial.parse(json.loads(line)) for line in text.splitlines() if line.strip()]

    def study_paths(self, study_id: Id) -> Dict[int, List[List[Optional[float]]]]:
        """{trial: [[x, y], …]} for trials 0–99 so far, each decimated to at most 150 points."""
        doc = self._json("GET", f"/api/studies/{_id(study_id)}/paths")
        return {p["trial"]: p["path"] for p in doc["paths"]}

    def study_events(self, study_id: Id,
                     last_event_id: Optional[Union[int, str]] = None) -> Iterator[AnyEvent]:
        """The study's events as they arrive (Status, TrialEvent, Done last), resumed like
        events()."""
        return self._events(f"/api/studies/{_id(study_id)}/events", last_event_id)

    # ---- event streams ----

    def _events(self, path: str, last_event_id: Optional[Union[int, str]]) -> Iterator[AnyEvent]:
        last = None if last_event_id is None else int(last_event_id)
        failures = 0
        while True:
            headers = {"Accept": "text/event-stream"}
            if last is not None:
                headers["Last-Event-ID"] = str(last)
            url = self._url(path)
            try:
                res = self._open("GET", path, headers=headers)
            except errors.ConnectionFailed as e:
                failures += 1
                if failures > self.max_reconnects:
                    raise self._gave_up(url, e.reason) from e
                time.sleep(self.reconnect_delay)
                continue
            progressed = False
            cause: Any
            try:
                with res:
                    for event_id, event_type, data in parse_stream(res):
                        number = int(event_id) if event_id is not None else None
                        if (number is not None and last is not None and number <= last
                                and event_type != "done"):
                            continue  # sent again after a reconnection: already yielded
                        # A done at or below `last`: the server's answer to a resume at or
                        # after a finished stream's last id (the iteration had not seen it).
                        event = typed_event(number, event_type, json.loads(data))
                        if number is not None:
                            last = number
                        progressed = True
                        yield event
                        if event_type == "done":
                            return
            except (http.client.HTTPException, OSError) as e:
                cause = e  # cut mid-stream: resume after `last`
            else:
                cause = "the stream ended before its done event"
            failures = 0 if progressed else failures + 1
            if failures > self.max_reconnects:
                raise self._gave_up(url, cause)
            time.sleep(self.reconnect_delay if failures else 0)

    def _gave_up(self, url: str, cause: Any) -> errors.ConnectionFailed:
        return errors.ConnectionFailed(url, f"{cause} ({self.max_reconnects} reconnections without "
                                            "a new event)")


def _id(value: Id) -> str:
    """A run or study id for a path: 7, "7", a Run or a Study → "7"; anything else is refused."""
    text = str(getattr(value, "id", value))
    if not text.isdigit():
        raise ValueError(f"an id is a positive integer, got {value!r}")
    return text


def _pause(poll: float, deadline: Optional[float]) -> float:
    if deadline is None:
        return poll
    return max(0.0, min(poll, deadline - time.monotonic()))
