"""One interpreter for the code blocks of one doc file (tests/test_docs_examples.py).

``python doc_interpreter.py serve SOCKET`` imports lfdassist and what its commands use,
once, then serves requests on the Unix socket ``SOCKET``: each is run in a child forked
from it, with the caller's working folder, environment, standard streams and arguments,
and the child's exit status goes back to the caller. A request is ``lfdassist ARGS...``
(the command line, as ``python -m lfdassist ARGS...`` runs it) or ``python CODE`` (a
Python block, as ``python -c CODE`` runs it).

``python -S doc_interpreter.py call SOCKET lfdassist ARGS...`` is the caller: what the
doc's shell runs for ``lfdassist``. It imports nothing but the standard library, passes
its own standard streams to the server and exits with the command's status.
"""

from __future__ import annotations

import importlib
import json
import os
import socket
import sys
import traceback
from typing import Any

# What the docs' commands import: paid once, by the server, not by each command.
PRELOAD = ("lfdassist.cli", "lfdassist.demo", "lfdassist.io", "lfdassist.sim", "lfdassist.study")
PRELOAD += ("matplotlib.pyplot",)


def _run(request: dict[str, Any]) -> int:
    """Run one request in this (forked) process; its exit status."""
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    if request["kind"] == "lfdassist":
        from lfdassist.cli import main

        sys.argv = ["lfdassist", *request["args"]]
        try:
            return main(request["args"])
        except SystemExit as exc:
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    sys.argv = ["-c", *request["args"][1:]]
    try:
        exec(compile(request["args"][0], "<string>", "exec"), {"__name__": "__main__"})
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        traceback.print_exc()
        return 1
    return 0


def serve(path: str) -> None:
    """Import what the commands use, then fork a child per request until an empty one."""
    for name in PRELOAD:
        importlib.import_module(name)

    server = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    server.bind(path)
    server.listen()
    print("ready", flush=True)
    while True:
        conn, _ = server.accept()
        with conn:
            message, fds, _, _ = socket.recv_fds(conn, 1 << 22, 3)
            if not message:
                return
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                code = 1
                try:
                    server.close()
                    for target, fd in enumerate(fds):
                        os.dup2(fd, target)
                    code = _run(json.loads(message))
                finally:
                    sys.stdout.flush()
                    sys.stderr.flush()
                    os._exit(code)
            for fd in fds:
                os.close(fd)
            _, status = os.waitpid(pid, 0)
            conn.send(str(os.waitstatus_to_exitcode(status)).encode())


def call(
    path: str,
    args: list[str],
    streams: tuple[int, int, int] = (0, 1, 2),
    cwd: str | None = None,
    env: dict[str, str] | None = None,
) -> int:
    """Run ``args`` (``lfdassist ...`` or ``python CODE``) in the server; its exit status.

    ``streams`` are the file descriptors of its stdin, stdout and stderr; ``cwd`` and
    ``env`` default to this process's.
    """
    request = {
        "kind": args[0],
        "args": args[1:],
        "cwd": cwd or os.getcwd(),
        "env": dict(os.environ) if env is None else env,
    }
    with socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET) as conn:
        conn.connect(path)
        socket.send_fds(conn, [json.dumps(request).encode()], list(streams))
        reply = conn.recv(64)
    return int(reply) if reply else 1


def stop(path: str) -> None:
    """End the server (an empty request)."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET) as conn:
        conn.connect(path)
        conn.send(b"")


if __name__ == "__main__":
    if sys.argv[1] == "serve":
        serve(sys.argv[2])
    else:
        sys.exit(call(sys.argv[2], sys.argv[3:]))
