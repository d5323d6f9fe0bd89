"""The errors the client raises: one class per way a request can fail.

Every error of the server is a JSON document {"error": message, "field": name-or-null}; the
client keeps both. Nothing is swallowed: an answer the client does not expect raises ApiError.
"""

from typing import Any, Dict, List, Optional, Type


class CdncError(Exception):
    """Base class of every error this package raises."""


class ConnectionFailed(CdncError, ConnectionError):
    """The server could not be reached (refused, reset, timed out); the message names the URL."""

    def __init__(self, url: str, reason: Any) -> None:
        self.url = url
        self.reason = reason
        super().__init__(f"cannot reach {url}: {reason}")


class ApiError(CdncError):
    """The server answered with an error status.

    `status` is the HTTP status, `message` the server's text, `field` the configuration field,
    query parameter or header at fault (or None), `document` the whole error body.
    """

    def __init__(self, status: int, message: str, field: Optional[str] = None,
                 url: Optional[str] = None, document: Optional[Dict[str, Any]] = None) -> None:
        self.status = status
        self.message = message
        self.field = field
        self.url = url
        self.document = document if document is not None else {}
        where = f" (field {field})" if field else ""
        super().__init__(f"HTTP {status}{where}: {message}")


class ConfigError(ApiError, ValueError):
    """400: the configuration, a query parameter or a header is invalid; `.field` names the
    first field at fault, `.errors` every one: [{"field", "message"}], in the order the
    configuration declares them (one entry, that of `.field`, when the server sent no list)."""

    @property
    def errors(self) -> List[Dict[str, Any]]:
        listed = self.document.get("errors")
        if isinstance(listed, list) and listed:
            return [dict(e) for e in listed if isinstance(e, dict)]
        return [{"field": self.field, "message": self.message}]


class Unauthorized(ApiError):
    """401: a token is missing or not accepted (Client(token=...) or CDNC_TOKEN)."""


class Forbidden(ApiError, PermissionError):
    """403: the token is accepted but may not do this (a read-only token asked to change
    something)."""


class NotFound(ApiError, LookupError):
    """404: no such run or study (unknown, or dropped by the server's retention)."""


class Conflict(ApiError):
    """409: the run or study is in the wrong status; `.run_status` is the status it is in."""

    @property
    def run_status(self) -> Optional[str]:
        status = self.document.get("status")
        return status if isinstance(status, str) else None


class Busy(ApiError):
    """503 after the retries: the queue or the event streams are full.

    `retry_after` is the server's last Retry-After in seconds (None when it sent none).
    """

    def __init__(self, status: int, message: str, field: Optional[str] = None,
                 url: Optional[str] = None, document: Optional[Dict[str, Any]] = None,
                 retry_after: Optional[float] = None) -> None:
        super().__init__(status, message, field, url, document)
        self.retry_after = retry_after


_BY_STATUS: Dict[int, Type[ApiError]] = {400: ConfigError, 401: Unauthorized, 403: Forbidden,
                                         404: NotFound, 409: Conflict}


def error_for(status: int, message: str, field: Optional[str] = None, url: Optional[str] = None,
              document: Optional[Dict[str, Any]] = None) -> ApiError:
    """The exception for an error answer (ApiError for a status without a class of its own)."""
    return _BY_STATUS.get(status, ApiError)(status, message, field, url, document)
