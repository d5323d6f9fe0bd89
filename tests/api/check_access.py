"""Access control against the real server (docs/operations.md, "Access control").

usage: check_access.py CDNC_SERVER WEB_ROOT

Every route of the OpenAPI document without a token, with a wrong one, with the read token and
with the full token; sessions and their CSRF guard; the throttles; the token a non-loopback bind
makes; --no-auth; CORS; the security headers; the audit log; TLS with a certificate made here.
No credential may appear in a log line, an error body or /metrics.
"""
import http.client
import json
import os
import re
import shutil
import socket
import ssl
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from cdnc_server import Server  # noqa: E402

FULL = "full-token-0123456789abcdef0123"
READ = "read-token-0123456789abcdef0123"
failures = []
checks = 0


def check(ok, what):
    global checks
    checks += 1
    if not ok:
        failures.append(what)
        print("FAIL", what)


def operations(web_root):
    """(method, path) of every operation of the OpenAPI document, parameters filled in."""
    with open(os.path.join(web_root, "openapi.json"), encoding="utf-8") as f:
        doc = json.load(f)
    result = []
    for template, item in doc["paths"].items():
        path = re.sub(r"\{[^}]+\}", "1", template)
        for method in item:
            if method in ("get", "post", "delete", "put", "patch"):
                result.append((method.upper(), path))
    return result


def call(server, method, path, token=None, cookie=None, headers=None, body=None, source=None):
    """(status, headers, body text) over a fresh connection, optionally from another address."""
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30,
                                      source_address=(source, 0) if source else None)
    send = dict(headers or {})
    if token:
        send["Authorization"] = f"Bearer {token}"
    if cookie:
        send["Cookie"] = cookie
    data = None
    if method in ("POST", "PUT", "PATCH"):
        data = json.dumps({} if body is None else body).encode()
        send.setdefault("Content-Type", "application/json")
    conn.request(method, path, body=data, headers=send)
    res = conn.getresponse()
    text = res.read().decode("utf-8", "replace")
    conn.close()
    return res.status, res.headers, text


def body_for(path):
    # Cheap bodies: a short run, a short comparison; the others may be 400, which is no 401.
    if path in ("/api/runs", "/api/compare", "/api/simulate"):
        return {"trajectory": {"duration": 2}, "pso": {"particles": 2, "iterations": 1},
                "tuning": {"mode": "offline"}}
    return {}


def openapi_declares(web_root):
    with open(os.path.join(web_root, "openapi.json"), encoding="utf-8") as f:
        doc = json.load(f)
    schemes = doc["components"].get("securitySchemes", {})
    check(schemes.get("bearer", {}).get("scheme") == "bearer", "OpenAPI: no bearer security scheme")
    check(schemes.get("session", {}).get("in") == "cookie", "OpenAPI: no cookie session scheme")
    check({"bearer": []} in doc.get("security", []), "OpenAPI: no document-wide security")
    for template, item in doc["paths"].items():
        for method, op in item.items():
            if method not in ("get", "post", "delete"):
                continue
            if template == "/api/health":
                check(op.get("security") == [], "OpenAPI: /api/health is not public")
                continue
            wanted = {"401", "429"} | ({"403"} if method in ("post", "delete") else set())
            missing = wanted - set(op.get("responses", {}))
            check(not missing, f"OpenAPI: {method.upper()} {template} does not declare {sorted(missing)}")


def route_matrix(binary, web_root):
    server = Server(binary, web_root, "--token", FULL, "--read-token", READ, "--auth-failures", "100000")
    try:
        for method, path in operations(web_root):
            if path == "/sign-in":
                continue  # a public form that trades a token for a session: sessions() below
            public = method == "GET" and path == "/api/health"
            status, headers, text = call(server, method, path, body=body_for(path))
            if public:
                check(status == 200, f"{method} {path} without a token: {status}, want 200 (public)")
                continue
            check(status == 401, f"{method} {path} without a token: {status}, want 401")
            check(headers.get("WWW-Authenticate", "").startswith("Bearer"), f"{method} {path}: 401 without WWW-Authenticate")
            check(json.loads(text).get("error"), f"{method} {path}: 401 without a JSON error")
            status, headers, _ = call(server, method, path, token="wrong", body=body_for(path))
            check(status == 401, f"{method} {path} with a wrong token: {status}, want 401")
            status, _, _ = call(server, method, path, token=READ, body=body_for(path))
            if (method, path) == ("DELETE", "/api/session"):
                check(status == 204, f"sign-out with the read token: {status}, want 204 (any role may sign out)")
            elif method in ("POST", "DELETE"):
                check(status == 403, f"{method} {path} with the read token: {status}, want 403")
            else:
                check(status not in (401, 403, 429), f"{method} {path} with the read token: {status}")
            status, _, text = call(server, method, path, token=FULL, body=body_for(path))
            check(status not in (401, 403, 429), f"{method} {path} with the full token: {status} {text[:120]}")
        status, _, _ = call(server, "GET", "/metrics")
        check(status == 401, f"/metrics without a token: {status}")
        status, _, metrics = call(server, "GET", "/metrics", token=READ)
        check(status == 200 and FULL not in metrics and READ not in metrics, "/metrics with the read token")
        status, _, _ = call(server, "GET", "/")
        check(status == 200, f"static / without a token: {status}, want 200")
        status, _, _ = call(server, "GET", "/js/main.js")
        check(status == 200, f"static /js/main.js without a token: {status}")

        # The security headers on a static file, an API answer and an error.
        for method, path, token in (("GET", "/", None), ("GET", "/api/config", FULL), ("GET", "/api/runs/99", FULL),
                                    ("GET", "/api/config", None)):
            _, headers, _ = call(server, method, path, token=token)
            csp = headers.get("Content-Security-Policy", "")
            check("default-src 'self'" in csp and "frame-ancestors 'none'" in csp, f"{path}: CSP {csp!r}")
            check(headers.get("X-Content-Type-Options") == "nosniff", f"{path}: no nosniff")
            check(headers.get("Referrer-Policy") == "no-referrer", f"{path}: no Referrer-Policy")
            check("Strict-Transport-Security" not in headers, f"{path}: HSTS over plain HTTP")
            check("Access-Control-Allow-Origin" not in headers, f"{path}: CORS without --cors-origin")

        # The audit trail: every POST and DELETE with address, role, route, status; no credential.
        log = server.text()
        audits = re.findall(r"audit: (\S+) role=(\w+) (POST|DELETE) (\S+) -> (\d+)", log)
        check(any(a[1] == "full" and a[3] == "/api/runs" and a[4] == "201" for a in audits), "no audit line of a run")
        check(any(a[1] == "read" and a[4] == "403" for a in audits), "no audit line of a refused read-token POST")
        check(any(a[1] == "none" and a[4] == "401" for a in audits), "no audit line of an unauthenticated POST")
        check(all(a[0] == "127.0.0.1" for a in audits), "audit lines without the client address")
        check(FULL not in log and READ not in log, "a token in the server log")
    finally:
        server.stop()


def sessions(binary, web_root):
    server = Server(binary, web_root, "--token", FULL, "--read-token", READ, "--session-hours", "0.0005")
    try:
        origin = f"http://127.0.0.1:{server.port}"
        status, headers, _ = call(server, "GET", f"/?token={FULL}")
        cookie_header = headers.get("Set-Cookie", "")
        check(status == 303 and headers.get("Location") == "/", f"sign-in: {status} {headers.get('Location')}")
        for attribute in ("HttpOnly", "SameSite=Strict", "Path=/"):
            check(attribute in cookie_header, f"session cookie without {attribute}: {cookie_header}")
        check("Secure" not in cookie_header, "a Secure cookie over plain HTTP")
        cookie = cookie_header.split(";")[0]
        session_id = cookie.split("=", 1)[1]
        check(FULL not in cookie and len(session_id) >= 32, "the cookie holds the token or a short id")
        status, _, _ = call(server, "GET", "/api/runs", cookie=cookie)
        check(status == 200, f"GET with the session: {status}")
        status, _, _ = call(server, "GET", "/api/runs", cookie="cdnc_session=forged")
        check(status == 401, f"GET with a forged session: {status}")
        run = {"trajectory": {"duration": 2}, "tuning": {"mode": "offline"}, "pso": {"particles": 2, "iterations": 1}}
        status, _, _ = call(server, "POST", "/api/runs", cookie=cookie, body=run)
        check(status == 403, f"cookie POST without Origin or Referer: {status}, want 403")
        status, _, text = call(server, "POST", "/api/runs", cookie=cookie, body=run,
                               headers={"Origin": "http://evil.example"})
        check(status == 403 and "Origin" in json.loads(text)["error"], f"cross-site cookie POST: {status}")
        status, _, _ = call(server, "POST", "/api/runs", cookie=cookie, body=run, headers={"Origin": origin})
        check(status == 201, f"same-origin cookie POST: {status}, want 201")
        status, _, _ = call(server, "POST", "/api/runs", cookie=cookie, body=run, headers={"Referer": origin + "/"})
        check(status == 201, f"same-origin cookie POST by Referer: {status}, want 201")
        status, _, _ = call(server, "DELETE", "/api/runs/1", cookie=cookie, headers={"Origin": "http://evil.example"})
        check(status == 403, f"cross-site cookie DELETE: {status}, want 403")
        # A read-token session may read, not change.
        _, headers, _ = call(server, "GET", f"/?token={READ}")
        read_cookie = headers.get("Set-Cookie", "").split(";")[0]
        status, _, _ = call(server, "POST", "/api/runs", cookie=read_cookie, body=run, headers={"Origin": origin})
        check(status == 403, f"read session POST: {status}, want 403")
        status, _, _ = call(server, "GET", "/api/runs", cookie=read_cookie)
        check(status == 200, f"read session GET: {status}")
        status, _, page = call(server, "GET", "/?token=wrong")
        check(status == 401 and "wrong" not in page, f"sign-in with a wrong token: {status}")
        # The session expires (1.8 s here).
        time.sleep(2.2)
        status, _, _ = call(server, "GET", "/api/runs", cookie=cookie)
        check(status == 401, f"GET with an expired session: {status}, want 401")
        log = server.text()
        check(session_id not in log and FULL not in log, "a session id or token in the log")
    finally:
        server.stop()
    # Sessions are dropped on restart.
    server = Server(binary, web_root, "--token", FULL)
    try:
        _, headers, _ = call(server, "GET", f"/?token={FULL}")
        cookie = headers.get("Set-Cookie", "").split(";")[0]
    finally:
        server.stop()
    server = Server(binary, web_root, "--token", FULL)
    try:
        status, _, _ = call(server, "GET", "/api/runs", cookie=cookie)
        check(status == 401, f"a session after a restart: {status}, want 401")
    finally:
        server.stop()


def throttles(binary, web_root):
    server = Server(binary, web_root, "--host", "0.0.0.0", "--token", FULL, "--max-runs-per-minute", "2")
    try:
        statuses = [call(server, "GET", "/api/runs", token=f"guess-{i}")[0] for i in range(10)]
        check(statuses == [401] * 10, f"ten wrong tokens: {statuses}")
        status, headers, _ = call(server, "GET", "/api/runs", token="guess-11")
        check(status == 429 and int(headers.get("Retry-After", "0")) >= 1, f"the 11th wrong token: {status}")
        status, _, _ = call(server, "GET", "/api/runs", token=FULL)
        check(status == 200, f"a valid token from the throttled address: {status}, want 200 (only wrong tokens are throttled)")
        status, _, _ = call(server, "GET", "/api/runs", token=FULL, source="127.0.0.2")
        check(status == 200, f"a valid token from another address: {status}, want 200")
        run = {"trajectory": {"duration": 2}, "tuning": {"mode": "offline"}, "pso": {"particles": 2, "iterations": 1}}
        statuses = [call(server, "POST", "/api/runs", token=FULL, body=run, source="127.0.0.3")[0] for _ in range(3)]
        check(statuses[:2] == [201, 201] and statuses[2] == 429, f"--max-runs-per-minute 2: {statuses}")
        status, _, _ = call(server, "POST", "/api/runs", token=FULL, body=run, source="127.0.0.4")
        check(status == 201, f"runs from another address: {status}")
    finally:
        server.stop()


def generated_token(binary, web_root):
    server = Server(binary, web_root, "--host", "0.0.0.0")
    try:
        match = re.search(r"open the dashboard at http://0\.0\.0\.0:(\d+)/\?token=([0-9a-f]+)", server.text())
        check(match is not None, "no sign-in URL logged for a 0.0.0.0 bind without a token")
        if match:
            token = match.group(2)
            check(int(match.group(1)) == server.port, "the sign-in URL names another port")
            check(len(token) * 4 >= 128, f"the generated token has {len(token) * 4} bits")
            check(call(server, "GET", "/api/runs")[0] == 401, "a 0.0.0.0 bind without a token is open")
            check(call(server, "GET", "/api/runs", token=token)[0] == 200, "the generated token is refused")
            check(server.text().count(token) == 1, "the generated token is logged more than once")
    finally:
        server.stop()
    server = Server(binary, web_root, "--host", "0.0.0.0", "--no-auth")
    try:
        check(call(server, "GET", "/api/runs")[0] == 200, "--no-auth still asks for a token")
        check(re.search(r"\[warning\].*--no-auth", server.text()) is not None, "--no-auth logs no warning")
    finally:
        server.stop()
    server = Server(binary, web_root, env={**os.environ, "CDNC_TOKEN": FULL})
    try:
        check(call(server, "GET", "/api/runs")[0] == 401, "CDNC_TOKEN is not required")
        check(call(server, "GET", "/api/runs", token=FULL)[0] == 200, "CDNC_TOKEN is refused")
    finally:
        server.stop()
    folder = tempfile.mkdtemp(prefix="cdnc-access-")
    try:
        path = os.path.join(folder, "read-token")
        with open(path, "w") as f:
            f.write(READ + "\n")
        server = Server(binary, web_root, "--token", FULL, "--read-token-file", path)
        try:
            check(call(server, "GET", "/api/runs", token=READ)[0] == 200, "--read-token-file is refused")
            check(call(server, "DELETE", "/api/runs/1", token=READ)[0] == 403, "--read-token-file may delete")
        finally:
            server.stop()
        missing = subprocess.run([binary, "--token-file", os.path.join(folder, "none"), "--data-dir", ""],
                                 capture_output=True, text=True, timeout=10)
        check(missing.returncode == 2 and "--token-file" in missing.stdout + missing.stderr,
              f"a missing --token-file: exit {missing.returncode}")
    finally:
        shutil.rmtree(folder)


def cors(binary, web_root):
    allowed = "http://notebook.example:8888"
    server = Server(binary, web_root, "--token", FULL, "--cors-origin", allowed)
    try:
        preflight = {"Origin": allowed, "Access-Control-Request-Method": "POST",
                     "Access-Control-Request-Headers": "authorization, content-type"}
        status, headers, _ = call(server, "OPTIONS", "/api/runs", headers=preflight)
        check(status == 204 and headers.get("Access-Control-Allow-Origin") == allowed, f"preflight: {status}")
        check("Authorization" in headers.get("Access-Control-Allow-Headers", ""), "preflight without Authorization")
        status, headers, _ = call(server, "OPTIONS", "/api/runs", headers={**preflight, "Origin": "http://evil.example"})
        check("Access-Control-Allow-Origin" not in headers, "a preflight of another origin is allowed")
        status, headers, _ = call(server, "GET", "/api/runs", token=FULL, headers={"Origin": allowed})
        check(status == 200 and headers.get("Access-Control-Allow-Origin") == allowed, "GET from the allowed origin")
        status, headers, _ = call(server, "GET", "/api/runs", token=FULL, headers={"Origin": "http://evil.example"})
        check("Access-Control-Allow-Origin" not in headers, "GET from another origin gets CORS")
    finally:
        server.stop()


def tls(binary, web_root):
    folder = tempfile.mkdtemp(prefix="cdnc-tls-")
    cert, key = os.path.join(folder, "cert.pem"), os.path.join(folder, "key.pem")
    try:
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj", "/CN=localhost",
                        "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1", "-keyout", key, "-out", cert],
                       check=True, capture_output=True, timeout=60)
        server = Server(binary, web_root, "--tls-cert", cert, "--tls-key", key, "--token", FULL)
        try:
            check(re.search(r"listening on https://127\.0\.0\.1:", server.text()) is not None, "no https in the log")
            context = ssl.create_default_context(cafile=cert)

            def https(method, path, headers=None):
                conn = http.client.HTTPSConnection("127.0.0.1", server.port, context=context, timeout=30)
                conn.request(method, path, headers=headers or {})
                res = conn.getresponse()
                res.read()
                conn.close()
                return res.status, res.headers

            status, headers = https("GET", "/api/health")
            check(status == 200, f"HTTPS /api/health: {status}")
            check(headers.get("Strict-Transport-Security", "").startswith("max-age="), "no HSTS over TLS")
            check(https("GET", "/api/runs")[0] == 401, "HTTPS without a token")
            check(https("GET", "/api/runs", {"Authorization": f"Bearer {FULL}"})[0] == 200, "HTTPS with the token")
            # An event stream and a long poll over TLS: httplib's own pool serves them on a thread
            # each (the stream loop serves plain HTTP only), and they end as on plain HTTP.
            conn = http.client.HTTPSConnection("127.0.0.1", server.port, context=context, timeout=30)
            conn.request("POST", "/api/runs", body=json.dumps({"trajectory": {"duration": 2.0}, "realtime_factor": 0}),
                         headers={"Authorization": f"Bearer {FULL}", "Content-Type": "application/json"})
            res = conn.getresponse()
            run = json.loads(res.read())
            check(res.status == 201, f"HTTPS POST /api/runs: {res.status}")
            conn.request("GET", f"/api/runs/{run['id']}/events?only=status", headers={"Authorization": f"Bearer {FULL}"})
            res = conn.getresponse()
            stream = res.read().decode()
            check(res.status == 200 and "event: done" in stream and "event: sample" not in stream,
                  f"HTTPS event stream: {res.status} {stream[-200:]!r}")
            conn.request("GET", f"/api/runs/{run['id']}?wait=5", headers={"Authorization": f"Bearer {FULL}"})
            res = conn.getresponse()
            check(res.status == 200 and json.loads(res.read())["status"] == "done", "HTTPS long poll")
            conn.close()
            status, headers = https("GET", f"/?token={FULL}")
            check(status == 303 and "Secure" in headers.get("Set-Cookie", ""), "no Secure cookie over TLS")
            # A refused request's body is never parsed as the next request over TLS either
            # (issue 29, door 1): one answer, then the server ends the connection. The body goes
            # in the head's TLS record, and in a record of its own a moment later.
            smuggled = b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
            head = (b"POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                    b"Content-Length: " + str(len(smuggled)).encode() + b"\r\n\r\n")
            for split in (False, True):
                served = server.text().count("GET /api/health ")
                raw = socket.create_connection(("127.0.0.1", server.port), timeout=10)
                with context.wrap_socket(raw, server_hostname="localhost") as wrapped:
                    start = time.monotonic()
                    if split:
                        wrapped.sendall(head)
                        time.sleep(0.3)
                        wrapped.sendall(smuggled)
                    else:
                        wrapped.sendall(head + smuggled)
                    answer = b""
                    try:
                        while chunk := wrapped.recv(65536):
                            answer += chunk
                    except (ConnectionResetError, ssl.SSLError):
                        pass
                    elapsed = time.monotonic() - start
                where = "apart from" if split else "with"
                answers = re.findall(rb"(?m)^HTTP/1\.1 (\d+)", answer)
                check(answers == [b"401"], f"TLS, a body {where} the head: answers {answers}")
                check(elapsed < 3, f"TLS, a body {where} the head: the connection stayed open {elapsed:.1f} s")
                time.sleep(0.2)
                check(server.text().count("GET /api/health ") == served,
                      f"TLS, a body {where} the head: the smuggled request was served")
            # Plain HTTP on the TLS port gets no HTTP answer.
            plain = socket.create_connection(("127.0.0.1", server.port), timeout=10)
            plain.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            try:
                answer = plain.recv(4096)
            except (ConnectionResetError, socket.timeout):
                answer = b""
            plain.close()
            check(not answer.startswith(b"HTTP/1.1 200"), f"plain HTTP on the TLS port answered: {answer[:40]!r}")
            # TLS 1.2 offers forward secrecy only (issue 29): an RSA or DHE key exchange is refused.
            for suite, accepted in (("ECDHE-RSA-AES128-GCM-SHA256", True), ("AES128-SHA", False),
                                    ("AES256-GCM-SHA384", False), ("DHE-RSA-AES128-GCM-SHA256", False)):
                tls12 = ssl.create_default_context(cafile=cert)
                tls12.maximum_version = ssl.TLSVersion.TLSv1_2
                try:
                    tls12.set_ciphers(suite)
                except ssl.SSLError:
                    continue  # this client's OpenSSL no longer offers the suite at all
                try:
                    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as raw:
                        with tls12.wrap_socket(raw, server_hostname="localhost") as wrapped:
                            got = wrapped.cipher()[0]
                    check(accepted and got == suite, f"TLS 1.2 with {suite} was accepted")
                except ssl.SSLError:
                    check(not accepted, f"TLS 1.2 with {suite} was refused")
        finally:
            server.stop()
        bad = subprocess.run([binary, "--tls-cert", key, "--tls-key", key, "--data-dir", ""],
                             capture_output=True, text=True, timeout=10)
        check(bad.returncode == 2 and "--tls-cert" in bad.stdout + bad.stderr, f"a bad certificate: exit {bad.returncode}")
    finally:
        shutil.rmtree(folder)


def loopback_default(binary, web_root):
    server = Server(binary, web_root)
    try:
        check(call(server, "GET", "/api/runs")[0] == 200, "a loopback bind without a token asks for one")
        check(call(server, "POST", "/api/simulate", body={"controller": {"kind": "kanayama"}, "trajectory": {"duration": 2}})[0] == 200,
              "a loopback bind without a token refuses a POST")
    finally:
        server.stop()


def main():
    binary, web_root = sys.argv[1:3]
    openapi_declares(web_root)
    for part in (loopback_default, route_matrix, sessions, throttles, generated_token, cors, tls):
        before = len(failures)
        part(binary, web_root)
        print(("PASS" if len(failures) == before else "FAIL"), part.__name__)
    print(f"{checks - len(failures)} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
