"""A TCP relay in front of the SDK's server that lets clients of the old protocol name in.

The Foxglove SDK's WebSocket server accepts only the subprotocol
``foxglove.sdk.v1``, the current name of the Foxglove WebSocket protocol; a
client that offers only its former name, ``foxglove.websocket.v1`` (Lichtblick
before 1.22.1, ``@foxglove/ws-protocol``'s ``FoxgloveClient`` by default), gets
HTTP 400. The messages are the same under both names, so the relay changes
nothing but the name: in the client's upgrade request it offers
``foxglove.sdk.v1`` instead, and in the server's answer it names the protocol
back as the client asked. Every byte after the handshake passes through as it
is; the relay parses no WebSocket frame.
"""

from __future__ import annotations

import contextlib
import re
import socket
import threading

OLD, NEW = "foxglove.websocket.v1", "foxglove.sdk.v1"
#: An HTTP head larger than this is not a WebSocket upgrade: passed on as it is.
MAX_HEAD = 64 * 1024
_PROTOCOL = re.compile(rb"^(sec-websocket-protocol[ \t]*:[ \t]*)([^\r\n]*)\r\n", re.I | re.M)


def _read_head(conn: socket.socket) -> bytes:
    """Bytes up to and including the blank line that ends an HTTP head (or all there was)."""
    data = b""
    while b"\r\n\r\n" not in data and len(data) < MAX_HEAD:
        chunk = conn.recv(4096)
        if not chunk:
            break
        data += chunk
    return data


def rename_request(head: bytes) -> tuple[bytes, bool]:
    """The request offering ``foxglove.sdk.v1`` where it offered only the old name; renamed?"""
    end = head.find(b"\r\n\r\n")
    if end < 0:
        return head, False
    found = _PROTOCOL.search(head, 0, end + 2)
    if found is None:
        return head, False
    offered = [p.strip() for p in found.group(2).decode("latin-1").split(",")]
    if NEW in offered or OLD not in offered:
        return head, False
    line = found.group(1) + NEW.encode() + b"\r\n"
    return head[: found.start()] + line + head[found.end() :], True


def rename_response(head: bytes) -> bytes:
    """The server's answer naming the protocol as the client asked for it."""
    end = head.find(b"\r\n\r\n")
    found = _PROTOCOL.search(head, 0, end + 2) if end >= 0 else None
    if found is None or found.group(2).strip() != NEW.encode():
        return head
    line = found.group(1) + OLD.encode() + b"\r\n"
    return head[: found.start()] + line + head[found.end() :]


def _pump(source: socket.socket, sink: socket.socket) -> None:
    try:
        while chunk := source.recv(65536):
            sink.sendall(chunk)
    except OSError:
        pass
    finally:
        for conn in (sink, source):
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)


class Relay:
    """Listens on ``host:port`` and relays every connection to the server on ``upstream``.

    Raises:
        OSError: The port cannot be bound (in use, or not allowed).
    """

    def __init__(self, host: str, port: int, upstream: int) -> None:
        self.upstream = upstream
        self.listener = socket.create_server((host, port))
        self.port = int(self.listener.getsockname()[1])
        self.open: set[socket.socket] = set()
        #: The relay's own end towards the server, to the viewer it carries.
        self.viewers: dict[str, str] = {}
        self.lock = threading.Lock()
        self.closed = False
        threading.Thread(target=self._accept, name="lira-view-relay", daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, address = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self._carry, args=(conn, address), daemon=True).start()

    def _carry(self, client: socket.socket, address: tuple[str, int]) -> None:
        try:
            server = socket.create_connection(("127.0.0.1", self.upstream), timeout=5)
            server.settimeout(None)
        except OSError:
            client.close()
            return
        with self.lock:
            if self.closed:
                client.close()
                server.close()
                return
            self.open.update((client, server))
            here = server.getsockname()
            self.viewers[f"{here[0]}:{here[1]}"] = f"{address[0]}:{address[1]}"
        try:
            request, renamed = rename_request(_read_head(client))
            server.sendall(request)
            if renamed:
                client.sendall(rename_response(_read_head(server)))
            back = threading.Thread(target=_pump, args=(server, client), daemon=True)
            back.start()
            _pump(client, server)
            back.join()
        except OSError:
            pass
        finally:
            with self.lock:
                self.open.difference_update((client, server))
            client.close()
            server.close()

    def viewer(self, relayed: str) -> str:
        """The viewer's address behind the relay's connection ``relayed`` (``host:port``)."""
        with self.lock:
            return self.viewers.get(relayed, relayed)

    def close(self) -> None:
        """Stop listening and drop every connection."""
        with self.lock:
            self.closed = True
            conns = list(self.open)
        self.listener.close()
        for conn in conns:
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)
