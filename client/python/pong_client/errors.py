"""Exceptions raised by pong_client.

Every failure reaches the caller as a PongError: a server's error reply keeps the server's
code and message; a server that does not answer in time raises PongTimeout (also a built-in
TimeoutError), which names the endpoint. Nothing in pong_client blocks without a timeout.
"""

from pong.v1 import pong_pb2


class PongError(Exception):
    """An error from the Pong world service or from talking to it.

    Attributes:
        code: the server's pong.v1.ErrorCode value (an int, e.g.
            pong_pb2.ERROR_CODE_NOT_FOUND), or None for client-side failures.
        code_name: the ErrorCode's name ("ERROR_CODE_NOT_FOUND"), or None.
        server_message: the server's human-readable message ("" for client-side failures).
        endpoint: the request endpoint the error came from, when known.
    """

    def __init__(self, message, code=None, server_message="", endpoint=None):
        super().__init__(message)
        self.code = code
        self.code_name = _code_name(code)
        self.server_message = server_message
        self.endpoint = endpoint

    @classmethod
    def from_wire(cls, error, endpoint, request_kind):
        """Builds the exception for a pong.v1.Error reply to a `request_kind` request."""
        name = _code_name(error.code) or "ERROR_CODE_%d" % error.code
        text = "%s failed at %s: %s: %s" % (request_kind, endpoint, name, error.message)
        return cls(text, code=error.code, server_message=error.message, endpoint=endpoint)


class PongTimeout(PongError, TimeoutError):
    """No reply arrived within the timeout: the server is unavailable or too slow."""


class FrameError(PongError, ValueError):
    """A frame whose data does not decode: a size that does not match its encoding, or
    malformed run-length data. Also a built-in ValueError."""


def _code_name(code):
    if code is None:
        return None
    try:
        return pong_pb2.ErrorCode.Name(code)
    except ValueError:
        return None
