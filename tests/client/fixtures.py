"""What the client checks need beside the real server: a recording client, a TCP proxy that
cuts a connection mid-stream, and a stub HTTP server for what today's server does not do."""
import json
import socket
import threading
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from cdnc_client import Client


class RecordingClient(Client):
    """A Client that notes (method, path, query, headers) of every request it sends."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.sent = []

    def _open(self, method, path, body=None, query=None, headers=None, timeout=None, retry=True):
        self.sent.append((method, path, {k: v for k, v in (query or {}).items() if v is not None},
                          dict(headers or {})))
        return super()._open(method, path, body, query, headers, timeout, retry)


class CuttingProxy:
    """Forwards 127.0.0.1:port to the server; the first `cuts` connections whose request line
    contains `match` are closed after `after` bytes of the answer."""

    def __init__(self, upstream_port, match, after, cuts=1):
        self.upstream_port, self.match, self.after, self.cuts = upstream_port, match, after, cuts
        self.requests = []  # the head of every request, as text
        self.cut = 0
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.thread = threading.Thread(target=self._accept, daemon=True)
        self.thread.start()

    def _accept(self):
        while True:
            try:
                down, _ = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(down,), daemon=True).start()

    def _serve(self, down):
        up = socket.create_connection(("127.0.0.1", self.upstream_port))
        head = down.recv(65536)
        self.requests.append(head.decode("latin-1"))
        cut = self.match in head.split(b"\r\n", 1)[0].decode("latin-1") and self.cut < self.cuts
        if cut:
            self.cut += 1
        up.sendall(head)
        threading.Thread(target=self._pump, args=(down, up, None), daemon=True).start()
        self._pump(up, down, self.after if cut else None)

    @staticmethod
    def _pump(source, sink, limit):
        sent = 0
        try:
            while True:
                data = source.recv(4096 if limit is None else min(4096, limit - sent))
                if not data:
                    break
                sink.sendall(data)
                sent += len(data)
                if limit is not None and sent >= limit:
                    break
        except OSError:
            pass
        for s in (source, sink):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()

    def close(self):
        self.listener.close()


class Stub:
    """A tiny HTTP server answering through `handle(method, path, query, headers, body)` →
    (status, headers, body object); it records every request in `seen`."""

    def __init__(self, handle):
        stub = self
        self.seen = []

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def _any(self):
                url = urllib.parse.urlsplit(self.path)
                query = dict(urllib.parse.parse_qsl(url.query))
                length = int(self.headers.get("Content-Length") or 0)
                body = json.loads(self.rfile.read(length)) if length else None
                stub.seen.append((self.command, url.path, query, dict(self.headers), body))
                status, headers, answer = handle(self.command, url.path, query, self.headers, body)
                payload = json.dumps(answer).encode()
                self.send_response(status)
                for k, v in (headers or {}).items():
                    self.send_header(k, v)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(payload)))
                self.end_headers()
                self.wfile.write(payload)

            do_GET = do_POST = do_DELETE = _any

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self):
        self.server.shutdown()
        self.server.server_close()
